"""Calls of a trace, read with apitrace's own `apitrace dump` (no binary parsing here).

Each call keeps its number, name and argument text; arguments are parsed only when a call is
used (values.parse_arguments), so the many calls an import never looks at cost a split only.
Blobs (client memory: vertex arrays, indices) come from `apitrace dump --blobs`, which writes
one file per call into its working directory.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from . import TraceError
from .values import Blob, parse_arguments

_LINE = re.compile(r"(\d+) (\w+)\((.*)$")


@dataclass
class Call:
    no: int
    name: str
    rest: str  # the text after "name(": arguments, ")", and maybe " = ret" and " // fake"
    _args: dict | None = field(default=None, repr=False)

    @property
    def args(self) -> dict:
        if self._args is None:
            try:
                self._args = parse_arguments(_argument_text(self.rest))
            except ValueError as e:
                raise TraceError(f"call {self.no} {self.name}: cannot read its arguments ({e})") from None
        return self._args

    def arg(self, index: int):
        return list(self.args.values())[index]


def _argument_text(rest: str) -> str:
    """The text inside the call's parentheses (strings may hold parentheses)."""
    depth, in_str, esc = 0, False, False
    for i, ch in enumerate(rest):
        if in_str:
            if esc:
                esc = False
            elif ch == "\\":
                esc = True
            elif ch == '"':
                in_str = False
        elif ch == '"':
            in_str = True
        elif ch in "({":
            depth += 1
        elif ch in ")}":
            if depth == 0 and ch == ")":
                return rest[:i]
            depth -= 1
    raise ValueError("no closing parenthesis")


def apitrace() -> str:
    exe = shutil.which("apitrace")
    if not exe:
        raise TraceError("apitrace is not installed (Debian/Ubuntu: apt-get install apitrace)")
    return exe


def _run_dump(trace: Path, extra: list[str], cwd: str | None = None) -> str:
    cmd = [apitrace(), "dump", "--color=never", "--multiline=no", "--arg-names=yes", *extra, str(trace)]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, errors="replace")
    err = r.stderr.strip()
    if r.returncode != 0:
        raise TraceError(f"{trace}: apitrace dump failed: {err or 'exit code %d' % r.returncode}")
    if "unexpected end of file" in err:
        raise TraceError(f"{trace}: the trace is truncated (apitrace dump: {err.splitlines()[0]})")
    return r.stdout


def read_calls(trace: str | Path) -> list[Call]:
    """Every call of the trace, in order."""
    trace = Path(trace)
    if not trace.is_file():
        raise TraceError(f"{trace}: no such file")
    calls = []
    for line in _run_dump(trace, []).splitlines():
        m = _LINE.match(line)
        if m:
            calls.append(Call(int(m.group(1)), m.group(2), m.group(3)))
    if not any(c.name.startswith("gl") and not c.name.startswith(("glX", "wgl", "egl")) for c in calls):
        raise TraceError(f"{trace}: no GL calls in this trace (not a capture of a GL program?)")
    return calls


class Blobs:
    """The blobs of calls first..last, written by `apitrace dump --blobs` into a temporary
    directory and read back by call number; `close()` removes them."""

    def __init__(self, trace: Path, last: int):
        self.trace = Path(trace)
        self.dir = tempfile.mkdtemp(prefix="gl-trace-blobs-")
        self.text = _run_dump(self.trace.resolve(), ["--blobs", f"--calls=0-{last}"], cwd=self.dir)
        self._files: dict[int, list[str]] = {}
        for line in self.text.splitlines():
            m = _LINE.match(line)
            if m and "blob(" in line:
                self._files[int(m.group(1))] = re.findall(r'blob\("([^"]+)"\)', line)

    def read(self, call: Call, blob: Blob, index: int | None = None) -> bytes:
        """The bytes of `blob`, an argument of `call`; `index`: which of the call's blobs it
        is, in the order apitrace prints them (glMultiDrawElements has one per draw)."""
        names = self._files.get(call.no, [])
        if blob.file:
            names = [blob.file]
        elif index is not None:
            if index >= len(names):
                raise TraceError(f"call {call.no} {call.name}: its blob {index} was not written by apitrace dump --blobs")
            names = names[index:index + 1]
        for name in names:
            path = os.path.join(self.dir, name)
            try:
                data = Path(path).read_bytes()
            except OSError as e:
                raise TraceError(f"call {call.no} {call.name}: cannot read its blob {name} ({e.strerror})") from None
            if blob.size is None or len(data) == blob.size or len(names) == 1:
                if blob.size is not None and len(data) != blob.size:
                    raise TraceError(f"call {call.no} {call.name}: its blob holds {len(data)} bytes, "
                                     f"the trace says {blob.size}")
                return data
        raise TraceError(f"call {call.no} {call.name}: its blob ({blob.size} bytes) was not written by apitrace dump --blobs")

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)
