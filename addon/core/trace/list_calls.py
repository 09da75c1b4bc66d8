"""Display lists (GL 2.1 §5.4): glNewList, glEndList, glCallList, glCallLists, glListBase.
Commands are compiled as calls (machine.NOT_LISTED are executed, never compiled); array draws
are resolved when compiled (ArrayCalls._resolved), as GL dereferences the arrays then.
A mixin of machine.Machine."""
from __future__ import annotations

import numpy as np

from . import TraceError
from .values import Blob


class ListCalls:
    # --- display lists (§5.4) ---
    def _glNewList(self, call):
        self.compiling = (int(call.arg(0)), call.arg(1) == "GL_COMPILE_AND_EXECUTE", [])

    def _glEndList(self, call):
        if self.compiling is not None:
            number, _, calls = self.compiling
            self.lists[number] = calls
            self.compiling = None

    def _glListBase(self, call):
        self.list_base = int(call.arg(0))

    def _glCallList(self, call):
        self.call_list(int(call.arg(0)), call)

    def call_list(self, number, call):
        if number not in self.lists:
            return
        if self.depth_of_lists >= 64:  # GL_MAX_LIST_NESTING
            return
        self.depth_of_lists += 1
        try:
            for c in self.lists[number]:
                self._run(c)
        finally:
            self.depth_of_lists -= 1

    def _glCallLists(self, call):
        a = call.args
        lists = a.get("lists")
        n, kind = int(a.get("n", 0)), a.get("type")
        if isinstance(lists, list):
            numbers = lists[:n]
        elif isinstance(lists, str):
            numbers = [ord(ch) for ch in lists[:n]]
        else:
            if not isinstance(lists, Blob):
                raise TraceError(f"call {call.no} glCallLists: cannot read its list numbers ({lists!r})")
            data = self.blobs.read(call, lists)
            dt = {"GL_UNSIGNED_BYTE": "u1", "GL_BYTE": "i1", "GL_UNSIGNED_SHORT": "<u2", "GL_SHORT": "<i2",
                  "GL_UNSIGNED_INT": "<u4", "GL_INT": "<i4", "GL_FLOAT": "<f4"}.get(kind, "u1")
            numbers = np.frombuffer(data, dtype=dt, count=n).tolist()
        for k in numbers:
            self.call_list(self.list_base + int(k), call)

