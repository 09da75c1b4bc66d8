"""import-trace speed: each legacy test program (tests/trace_programs) built, run on Mesa under
Xvfb and captured, then imported; prints apitrace's own dump time, the import's work beyond it,
and the time per call, for every trace and the largest. A benchmark, not a timed test.

    python tests/bench/bench_trace_import.py [EXTRA.trace ...]
"""
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import trace_capture as tc  # noqa: E402
from gl_lighting.core.trace import dump, importer  # noqa: E402


def measure(trace: Path, out: Path, repeat: int = 3) -> dict:
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        calls = dump.read_calls(trace)
        t1 = time.perf_counter()
        blobs = dump.Blobs(trace, calls[-1].no) if any("blob(" in c.rest for c in calls) else None
        t2 = time.perf_counter()
        if blobs:
            blobs.close()
        result = importer.import_to_file(trace, out)
        t3 = time.perf_counter()
        dump_s = (t1 - t0) + (t2 - t1)
        row = {"calls": len(calls), "dump_s": dump_s, "work_s": (t3 - t2) - dump_s, "total_s": t3 - t2,
               "triangles": result.counts["triangles"], "draws": result.counts["draws"]}
        best = row if best is None or row["total_s"] < best["total_s"] else best
    return best


def main(extra):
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


if __name__ == "__main__":
    main(sys.argv[1:])
