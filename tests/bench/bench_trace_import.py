"""import-trace speed: each legacy test program (tests/trace_programs) built, run on Mesa under
Xvfb and captured, then imported; prints apitrace's own dump time, the import's work beyond it,
and the time per call, for every trace and the largest. With --blender, also File ▸ Import ▸
GL Trace into Blender's factory startup file (bpy module): the operator's whole time, of which
reading the frame into a Scene (trace_scene.load_frame, apitrace's dump included) and the scene
import (build and compile). A benchmark, not a timed test.

    python tests/bench/bench_trace_import.py [--blender] [EXTRA.trace ...]
"""
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import trace_capture as tc  # noqa: E402
from common import machine_line  # noqa: E402
from gl_lighting.core.trace import dump, importer  # noqa: E402


def measure(trace: Path, out: Path, repeat: int = 5) -> dict:
    """Best of `repeat` imports; apitrace's own time is what its dump runs take inside it."""
    real = dump._run_dump
    spent = [0.0]

    def timed(*args, **kwargs):
        t = time.perf_counter()
        try:
            return real(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - t

    best = None
    dump._run_dump = timed
    try:
        for _ in range(repeat):
            spent[0] = 0.0
            t0 = time.perf_counter()
            result = importer.import_to_file(trace, out)
            total = time.perf_counter() - t0
            calls = result.last_call + 1
            row = {"calls": calls, "dump_s": spent[0], "work_s": total - spent[0], "total_s": total,
                   "triangles": result.counts["triangles"], "draws": result.counts["draws"]}
            best = row if best is None or row["total_s"] < best["total_s"] else best
    finally:
        dump._run_dump = real
    return best


def measure_blender(trace: Path, repeat: int = 3) -> dict:
    """Best of `repeat` operator runs, each into a fresh factory startup file."""
    import bpy

    from gl_lighting.blender.scene_io import importer as scene_importer, trace_scene

    spent = {}

    def timed(name, fn):
        def wrapper(*args, **kwargs):
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[name] = spent.get(name, 0.0) + time.perf_counter() - t
        return wrapper

    real_load, real_build = trace_scene.load_frame, scene_importer.build_scene
    trace_scene.load_frame = timed("read_s", real_load)
    scene_importer.build_scene = timed("build_s", real_build)
    best = None
    try:
        for _ in range(repeat):
            bpy.ops.wm.read_homefile(use_factory_startup=True)
            spent.clear()
            t0 = time.perf_counter()
            try:
                bpy.ops.import_scene.gl_trace(filepath=str(trace))
            except RuntimeError as e:  # what the Blender layer does not build yet
                return {"refused": str(e).strip().split(": ", 2)[-1].split(":")[0]}
            row = dict(spent, total_s=time.perf_counter() - t0)
            best = row if best is None or row["total_s"] < best["total_s"] else best
    finally:
        trace_scene.load_frame, scene_importer.build_scene = real_load, real_build
    return best


def main(extra):
    blender = "--blender" in extra
    extra = [e for e in extra if e != "--blender"]
    tc.check_tools()
    work = Path(tempfile.mkdtemp(prefix="bench-trace-"))
    traces = []
    for src in sorted(tc.PROGRAMS.glob("*.c")):
        traces.append(tc.capture(tc.build(src, work), work).trace)
    traces += [Path(p) for p in extra]
    print(f"{'trace':28} {'calls':>6} {'draws':>6} {'tris':>7} {'dump s':>7} {'work s':>7} {'us/call':>8}")
    rows = []
    for t in traces:
        r = measure(t, work / (t.stem + ".json"))
        rows.append((t, r))
        print(f"{t.name:28} {r['calls']:6d} {r['draws']:6d} {r['triangles']:7d} {r['dump_s']:7.3f} "
              f"{r['work_s']:7.3f} {1e6 * r['work_s'] / r['calls']:8.1f}")
    t, r = max(rows, key=lambda tr: tr[1]["triangles"])
    print(f"largest: {t.name}: {r['triangles']} triangles, apitrace dump {r['dump_s']:.2f} s, "
          f"import work beyond it {r['work_s']:.2f} s ({1e6 * r['work_s'] / r['calls']:.0f} us per call)")
    if blender:
        import gl_lighting

        gl_lighting.register()
        print(f"\nFile > Import > GL Trace, best of 3: {'trace':28} {'read s':>7} {'build s':>8} {'total s':>8}")
        for t, _ in rows:
            b = measure_blender(t)
            if "refused" in b:
                print(f"{'':35} {t.name:28} refused: {b['refused']}")
                continue
            print(f"{'':35} {t.name:28} {b.get('read_s', 0):7.3f} {b.get('build_s', 0):8.3f} {b['total_s']:8.3f}")


if __name__ == "__main__":
    print(machine_line(), flush=True)
    main(sys.argv[1:])
    print(machine_line("end"))
