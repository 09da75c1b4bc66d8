"""Work in a forked child process, its value or its error handed back through a pipe.

For the checker's reference beside Blender: a thread would run the reference's Python in turns
with Blender's (one GIL: a hand-over every 5 ms, each waiting on the scheduler when the machine
is busy), where a child process runs it on a core of its own. Forking copies only the calling
thread, so it is offered only while this process runs no other thread, and never once Blender
is imported (its worker threads and their locks would be copied half-held into the child).
"""
from __future__ import annotations

import functools
import importlib
import os
import pickle
import signal
import sys
import threading

# the child's exit status when it could not even hand back its error
_BROKEN = 70


def can_fork() -> bool:
    """A fork is safe here: Linux (macOS's system libraries, numpy's Accelerate among them, are
    not fork-safe), bpy not imported, and no thread but this one."""
    return (sys.platform.startswith("linux") and hasattr(os, "fork") and "bpy" not in sys.modules
            and threading.active_count() == 1)


def _error_parts(e: BaseException) -> tuple:
    """An exception as what rebuilds it: exceptions whose __init__ takes other arguments than
    their message (GLStateError(path, value, rule)) do not come back through pickle alone."""
    kind = type(e)
    state = dict(getattr(e, "__dict__", {}))
    try:
        pickle.dumps(state)
    except Exception:
        state = {}
    try:
        pickle.dumps(e.args)
        args = e.args
    except Exception:
        args = (str(e),)
    return kind.__module__, kind.__qualname__, args, state


def _rebuilt(module: str, qualname: str, args: tuple, state: dict) -> BaseException:
    try:
        kind = functools.reduce(getattr, qualname.split("."), importlib.import_module(module))
        e = kind.__new__(kind)
        e.args = args
        e.__dict__.update(state)
        return e
    except Exception:  # a class that cannot be found or made again here: its name and message kept
        return RuntimeError(f"{module}.{qualname}: {args[0] if len(args) == 1 else args}")


class Forked:
    """fn(*args) in a forked child (only where can_fork()): result() waits for it and returns its
    value or raises its error, as the call itself would have there; wait() only waits. The value
    must pickle (numpy arrays do)."""

    def __init__(self, fn, *args):
        if not can_fork():
            raise RuntimeError("Forked: this process cannot fork safely (not Linux, bpy imported, or other threads)")
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: never back into the caller's code, no exit functions, no teardown
            status = 0
            try:
                os.close(read)
                try:
                    payload = pickle.dumps(("value", fn(*args)), protocol=pickle.HIGHEST_PROTOCOL)
                except BaseException as e:  # handed to result(), KeyboardInterrupt included
                    payload = pickle.dumps(("error", _error_parts(e)), protocol=pickle.HIGHEST_PROTOCOL)
                with os.fdopen(write, "wb") as f:
                    f.write(payload)
            except BaseException:  # the parent went away (a broken pipe) or the value would not pickle
                status = _BROKEN
            finally:
                os._exit(status)
        os.close(write)
        self._pid, self._read, self._outcome = pid, read, None

    def _finish(self) -> tuple:
        if self._outcome is None:
            # read before reaping: a child whose value exceeds the pipe's buffer waits for the reader
            with os.fdopen(self._read, "rb") as f:
                payload = f.read()
            _, status = os.waitpid(self._pid, 0)
            try:
                self._outcome = pickle.loads(payload)
            except Exception:
                code = os.waitstatus_to_exitcode(status)
                how = f"was killed by signal {-code}" if code < 0 else f"ended with status {code}"
                self._outcome = ("error", ("builtins", "RuntimeError",
                                           (f"the reference's process {how} before handing back a result",), {}))
        return self._outcome

    def wait(self) -> None:
        self._finish()

    def cancel(self) -> None:
        """Ends the child now (its result is not wanted: the caller failed first) and reaps it."""
        if self._outcome is None:
            try:
                os.kill(self._pid, signal.SIGKILL)
            except ProcessLookupError:  # already ended, not yet reaped
                pass
            os.close(self._read)
            os.waitpid(self._pid, 0)
            self._outcome = ("error", ("builtins", "RuntimeError", ("the reference's process was cancelled",), {}))

    def result(self):
        kind, value = self._finish()
        if kind == "error":
            raise _rebuilt(*value)
        return value
