"""Settings changed for a while and put back: what a render, a save or a reference changes
in the user's file is restored afterwards, in reverse order."""


class Saved:
    """Remembers attributes before they are changed, and puts them back (in reverse)."""

    def __init__(self):
        self._items = []

    def set(self, owner, name, value):
        self._items.append((owner, name, getattr(owner, name)))
        setattr(owner, name, value)

    def restore(self):
        while self._items:
            owner, name, value = self._items.pop()
            try:
                setattr(owner, name, value)
            except (AttributeError, TypeError, ReferenceError):
                pass
