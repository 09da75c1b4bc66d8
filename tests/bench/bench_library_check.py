"""A whole material library checked in one process: the Red Book's 24 teapots.c materials, by
Cycles, per vertex (GL_SMOOTH), on the standard sphere (32 x 17, 96 x 96 a tile) under the
standard rig, as a keeper runs it.

    <venv>/bin/python tests/bench/bench_library_check.py [--repeats N] [--sphere FILE:NAME]

1. The whole command, `python -m gl_lighting check --materials presets/materials/redbook-teapots.json`,
   in a fresh process each time: wall seconds from start to exit (importing bpy included), and
   where the time went (summary.json's seconds).
2. The two layouts in one process (library_check.check_library, layout="grid" and "swap"): all
   spheres in one scene rendered once, against one sphere rendered once per material with its
   values swapped in. Medians of N runs; asserts nothing about time.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import machine_line

ROOT = Path(__file__).resolve().parents[2]
TEAPOTS = ROOT / "presets" / "materials" / "redbook-teapots.json"
STAGES = ("import_bpy", "load", "build_compile", "reference", "render", "compare", "contact_sheet")


def whole_command(sphere: str | None, out: Path) -> tuple[float, dict]:
    cmd = [sys.executable, "-m", "gl_lighting", "check", "--materials", str(TEAPOTS), "--out", str(out)]
    if sphere:
        cmd += ["--sphere", sphere]
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=os.environ.copy())
    wall = time.perf_counter() - t
    if p.returncode != 0:
        raise SystemExit(f"the check failed ({p.returncode}): {p.stderr or p.stdout}")
    return wall, json.loads((out / "summary.json").read_text())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sphere", default=None)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        walls, runs = [], []
        for i in range(args.repeats):
            wall, summary = whole_command(args.sphere, Path(tmp) / f"cmd{i}")
            walls.append(wall)
            runs.append(summary["seconds"])
        print(f"whole command, {summary['counts']['materials']} materials, {summary['layout']} layout, "
              f"tile {summary['sphere']['tile'][0]}x{summary['sphere']['tile'][1]}: median {statistics.median(walls):.2f} s "
              f"wall (runs: {', '.join(f'{w:.2f}' for w in walls)}); worst max error "
              f"{summary['worst']['max_error_255']:.4f}/255 ({summary['worst']['material']})")
        total = statistics.median(r["total"] for r in runs)
        print(f"  inside check_library: {total:.2f} s; before it (Python, numpy, the CLI) and after "
              f"(Blender's exit) {statistics.median(walls) - total:.2f} s")
        for stage in STAGES:
            print(f"  {stage:14s} {statistics.median(r[stage] for r in runs):.3f} s")

        from gl_lighting import library_check

        library_check.check_library(TEAPOTS, Path(tmp) / "warm-up", sphere=args.sphere)  # bpy, sampler calibration
        for layout in ("grid", "swap", "grid", "swap"):
            times, stages = [], []
            for i in range(args.repeats):
                t = time.perf_counter()
                summary, ok = library_check.check_library(TEAPOTS, Path(tmp) / f"{layout}{i}", layout=layout,
                                                          sphere=args.sphere)
                times.append(time.perf_counter() - t)
                stages.append(summary["seconds"])
                assert ok, summary["worst"]
            print(f"layout {layout}: median {statistics.median(times):.2f} s in one process "
                  f"(worst {summary['worst']['max_error_255']:.4f}/255); "
                  + ", ".join(f"{k} {statistics.median(s[k] for s in stages):.3f}" for k in STAGES))
    return 0


if __name__ == "__main__":
    print(machine_line(), flush=True)
    status = main()
    print(machine_line("end"))
    raise SystemExit(status)
