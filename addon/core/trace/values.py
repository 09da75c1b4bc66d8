"""apitrace dump's argument text parsed into Python values.

`apitrace dump` prints each call as `N name(arg = value, ...) [= ret] [// fake]`. Values are
numbers, enums (`GL_LIGHT0`), bitmasks (`A | B`), `True`/`False`, `NULL`, pointers (`0x...`),
arrays and structs in braces, strings, `&value` (a pointer to an output), and `blob(n)` or
`blob("file")` for client memory.
"""
from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class Blob:
    size: int | None  # bytes, when dumped without --blobs
    file: str | None  # the file --blobs wrote


@dataclass(frozen=True)
class Pointer:
    address: int


_TOKEN = re.compile(r"""
    \s*(?:
      (?P<num>[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?|inf|nan))(?![\w.])
    | (?P<hex>0x[0-9a-fA-F]+)
    | (?P<str>"(?:[^"\\]|\\.)*")
    | (?P<name>[A-Za-z_][A-Za-z_0-9]*)
    | (?P<punct>[{}(),=&|])
    )""", re.VERBOSE)


class _Parser:
    def __init__(self, text: str):
        self.tokens = []
        pos, n = 0, len(text)
        while pos < n:
            m = _TOKEN.match(text, pos)
            if not m:
                if text[pos:].strip() == "":
                    break
                raise ValueError(f"cannot read {text[pos:pos + 20]!r}")
            pos = m.end()
            kind = m.lastgroup
            self.tokens.append((kind, m.group(kind)))
        self.i = 0

    def peek(self):
        return self.tokens[self.i] if self.i < len(self.tokens) else (None, None)

    def take(self):
        tok = self.peek()
        self.i += 1
        return tok

    def expect(self, value):
        kind, v = self.take()
        if v != value:
            raise ValueError(f"expected {value!r}, got {v!r}")

    def value(self):
        kind, v = self.take()
        if kind == "num":
            f = float(v)
            out = int(v) if re.fullmatch(r"[-+]?\d+", v) else f
        elif kind == "hex":
            out = Pointer(int(v, 16))
        elif kind == "str":
            out = bytes(v[1:-1], "utf-8").decode("unicode_escape")
        elif kind == "name":
            if v == "blob" and self.peek()[1] == "(":
                self.take()
                k, arg = self.take()
                self.expect(")")
                out = Blob(None, arg[1:-1]) if k == "str" else Blob(int(arg), None)
            elif v in ("True", "true"):
                out = True
            elif v in ("False", "false"):
                out = False
            elif v == "NULL":
                out = None
            else:
                out = v
        elif v == "&":
            out = self.value()
        elif v == "{":
            out = self._braces()
        else:
            raise ValueError(f"unexpected {v!r}")
        if self.peek()[1] == "|":  # a bitmask: a tuple of names (or numbers)
            parts = [out]
            while self.peek()[1] == "|":
                self.take()
                parts.append(self.value())
            return tuple(parts)
        return out

    def _braces(self):
        items, named = [], {}
        while self.peek()[1] != "}":
            if self.peek()[0] == "name" and self.i + 1 < len(self.tokens) and self.tokens[self.i + 1][1] == "=":
                key = self.take()[1]
                self.take()
                named[key] = self.value()
            else:
                items.append(self.value())
            if self.peek()[1] == ",":
                self.take()
        self.take()
        return named if named else items

    def arguments(self) -> dict:
        args = {}
        while self.i < len(self.tokens):
            key = self.take()[1]
            self.expect("=")
            args[key] = self.value()
            if self.peek()[1] == ",":
                self.take()
        return args


def parse_arguments(text: str) -> dict:
    """`a = 1, b = {1, 2}` -> {"a": 1, "b": [1, 2]}; ValueError on text it cannot read."""
    return _Parser(text).arguments()
