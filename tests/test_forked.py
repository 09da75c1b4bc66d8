"""forked.Forked: work in a child process hands back its value or its error as the call itself
would have (the checker's reference before Blender is imported), and is refused where a fork is
not safe."""
import subprocess
import sys
import threading

import pytest

from gl_lighting.core import forked
from gl_lighting.core.state import GLStateError

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks only on Linux")


def _in_child(fn):
    """fn() run in a fresh interpreter that has not imported bpy and runs one thread: the
    value repr'd on stdout, or the error's type and message."""
    code = ("import sys\nfrom gl_lighting.core import forked\n"
            "try:\n    print(repr(forked.Forked(" + fn + ").result()))\n"
            "except BaseException as e:\n    print(type(e).__module__, type(e).__name__, repr(str(e)), "
            "getattr(e, 'path', None), getattr(e, 'rule', None))\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    return p.stdout.strip()


def test_the_value_comes_back_from_the_child():
    # the child's pid differs from the parent's, and the array is the one it computed
    code = ("import os, numpy as np\nfrom gl_lighting.core import forked\n"
            "pid, a = forked.Forked(lambda n: (os.getpid(), np.arange(n, dtype=np.float64) / 3), 200_000).result()\n"
            "print(pid != os.getpid(), a.shape, a[3] == 1.0, a[-1] == 199_999 / 3)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "True (200000,) True True"  # 1.6 MB: more than a pipe's buffer


def test_an_error_comes_back_with_its_type_message_and_fields():
    # GLStateError(path, value, rule) does not unpickle from its message alone
    out = _in_child("lambda: (_ for _ in ()).throw(__import__('gl_lighting.core.state', fromlist=['x'])"
                    ".GLStateError('lights[0].spot_cutoff', 95.0, 'must be in [0, 90] or 180'))")
    assert out == ("gl_lighting.core.state GLStateError 'lights[0].spot_cutoff = 95: must be in [0, 90] or 180' "
                   "lights[0].spot_cutoff must be in [0, 90] or 180")
    out = _in_child("lambda: [][1]")
    assert out == "builtins IndexError 'list index out of range' None None"


def test_a_child_that_dies_is_an_error_naming_the_signal():
    out = _in_child("lambda: __import__('os').kill(__import__('os').getpid(), 9)")
    assert out == ("builtins RuntimeError \"the reference's process was killed by signal 9 before handing back "
                   "a result\" None None")


def test_wait_reaps_the_child_without_raising_its_error():
    code = ("import os\nfrom gl_lighting.core import forked\n"
            "job = forked.Forked(lambda: 1 / 0)\njob.wait()\n"
            "print(os.waitid(os.P_ALL, 0, os.WEXITED | os.WNOHANG) if hasattr(os, 'waitid') else None)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    # no child left to reap: waitid raises ChildProcessError
    assert p.returncode == 1 and "ChildProcessError" in p.stderr


def test_no_fork_while_another_thread_runs_or_once_bpy_is_imported(monkeypatch):
    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        assert not forked.can_fork()
        with pytest.raises(RuntimeError, match="cannot fork safely"):
            forked.Forked(lambda: 1)
    finally:
        stop.set()
        t.join()
    monkeypatch.setitem(sys.modules, "bpy", object())
    assert not forked.can_fork()


def test_error_parts_rebuild_an_exception_whose_init_takes_fields():
    e = GLStateError("materials.m.front.shininess", 200.0, "must be in [0, 128]")
    again = forked._rebuilt(*forked._error_parts(e))
    assert type(again) is GLStateError and str(again) == "materials.m.front.shininess = 200: must be in [0, 128]"
    assert (again.path, again.value, again.rule) == ("materials.m.front.shininess", 200.0, "must be in [0, 128]")
    # a class that cannot be found again keeps its name and message
    lost = forked._rebuilt("no_such_module", "Err", ("its message",), {})
    assert type(lost) is RuntimeError and str(lost) == "no_such_module.Err: its message"


def test_cancel_ends_a_long_child_at_once_and_reaps_it():
    code = ("import os, time\nfrom gl_lighting.core import forked\n"
            "job = forked.Forked(time.sleep, 60)\nt = time.perf_counter()\njob.cancel()\n"
            "print(time.perf_counter() - t < 5)\n"
            "try:\n    job.result()\nexcept RuntimeError as e:\n    print(e)\n"
            "try:\n    os.waitid(os.P_ALL, 0, os.WEXITED | os.WNOHANG)\nexcept ChildProcessError:\n    print('reaped')\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split("\n")[:3] == ["True", "the reference's process was cancelled", "reaped"]
