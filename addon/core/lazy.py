"""Fields computed on first read and kept, for results whose parts not every caller needs (a
render's masks: a colour-only render skips them; a fragment's barycentrics: shading by planes
needs none)."""
from __future__ import annotations

import threading


class Later:
    """A field's value still to be computed: fn() on first read."""

    __slots__ = ("fn", "lock")

    def __init__(self, fn):
        self.fn, self.lock = fn, threading.Lock()


class Lazy:
    """A field that holds a value, or a Later computed on first read and then kept in its place.
    A thread reading it while another computes it waits for that value (two masks on the threads
    share the fragments' barycentrics, computed once)."""

    def __set_name__(self, owner, name):
        self.name, self.slot = name, "_" + name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        value = obj.__dict__[self.slot]
        if isinstance(value, Later):
            with value.lock:
                if obj.__dict__[self.slot] is value:
                    obj.__dict__[self.slot] = value.fn()
            value = obj.__dict__[self.slot]
        return value

    def __set__(self, obj, value):
        obj.__dict__[self.slot] = value


def pending(obj, names) -> list[str]:
    """Those of `names` (Lazy fields of obj) not yet computed."""
    return [n for n in names if isinstance(obj.__dict__["_" + n], Later)]
