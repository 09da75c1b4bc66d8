import os
import sys

# One OpenBLAS thread, unless the caller chose: the checker's numpy work is many small matrices
# (a 4x4 inverse per object), and in a process where Blender's own worker threads are up, waking
# OpenBLAS's threads for each one cost milliseconds (1000 objects: 5.4 s of inverses, against
# 0.03 s with one thread). Set before the first import of numpy.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .cli import main  # noqa: E402

code = main()
if "bpy" in sys.modules:
    # Blender's own teardown at the interpreter's exit (every data-block freed, Cycles' device and
    # the thread pools stopped) writes nothing and took 0.3-0.4 s of a 1.2 s check here: once the
    # command's files are closed, the exit functions are run and the process ends without it
    import atexit

    sys.stdout.flush()
    sys.stderr.flush()
    atexit._run_exitfuncs()
    os._exit(code)
sys.exit(code)
