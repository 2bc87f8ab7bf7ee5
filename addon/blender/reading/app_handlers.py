"""Adding our functions to ``bpy.app.handlers`` lists, and taking them all out again.

Every module that installs a handler goes through ``add``/``remove``, so one place knows
them all: at interpreter exit they are removed, because the bpy 4.2 module crashes on exit
(SIGSEGV, exit code 139) while any Python function is left in a handler list (measured: a
single no-op ``load_post`` handler is enough; 5.0 does not crash). See docs/blender-notes.md.
"""

import atexit

import bpy

_installed: list = []  # (handler list name, function), in install order


def add(list_name: str, function) -> None:
    handlers = getattr(bpy.app.handlers, list_name)
    if function not in handlers:
        handlers.append(function)
    if (list_name, function) not in _installed:
        _installed.append((list_name, function))


def remove(list_name: str, function) -> None:
    handlers = getattr(bpy.app.handlers, list_name)
    while function in handlers:
        handlers.remove(function)
    while (list_name, function) in _installed:
        _installed.remove((list_name, function))


def remove_all() -> None:
    for list_name, function in reversed(list(_installed)):
        remove(list_name, function)


atexit.register(remove_all)
