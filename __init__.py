# Blender imports this folder as the extension's package. pytest, run from a clone whose
# folder is not a Python name (shading-models), imports this file alone, with no package:
# then there is nothing to delegate to.
if __package__:
    from .addon import register, unregister  # noqa: F401  (the extension's entry points)
