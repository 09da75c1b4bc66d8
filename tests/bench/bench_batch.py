"""Batch checks: 100 small scenes checked serially (--jobs 1, one process) and on two local Dask
workers (--jobs 2), measured side by side in one run, each command timed whole from the shell's
point of view (Python and bpy start-up included: paid once by the serial run, once per worker by
--jobs 2, plus the cluster's start).

    .venv/bin/python tests/bench/bench_batch.py [--scenes 100] [--size 64x64] [--rounds 2]

The scenes are the bundled presets cycled, each with its own light colour (so each has its own
content hash). Prints wall times, the ratio, the mean time of a task inside its worker, and the
machine's load average before and after (the machine may be shared: say so with the numbers).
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

ROOT = Path(__file__).resolve().parents[2]


def make_scenes(folder: Path, n: int) -> None:
    presets = sorted((ROOT / "presets" / "scenes").glob("*.json"))
    for i in range(n):
        d = json.loads(presets[i % len(presets)].read_text())
        for light in d.get("lights", []):
            light["diffuse"] = [0.5 + 0.5 * ((i * 37) % 100) / 100, 0.8, 1.0 - 0.3 * ((i * 13) % 10) / 10, 1.0]
        (folder / f"scene-{i:03d}.json").write_text(json.dumps(d))


def timed_check(scenes: Path, out: Path, size: str, jobs: int) -> dict:
    t = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "gl_lighting", "check", str(scenes), "--size", size, "--out", str(out),
                        "--jobs", str(jobs)], capture_output=True, text=True)
    wall = time.perf_counter() - t
    summary = json.loads((out / "summary.json").read_text())
    if p.returncode != 0:
        sys.exit(f"--jobs {jobs} exited {p.returncode}: {p.stderr[-2000:]}")
    task = [r["seconds"] for r in summary["tasks"]]
    return {"jobs": jobs, "wall": wall, "task_mean": statistics.mean(task), "task_sum": sum(task),
            "tasks": len(task), "workers": len({r["worker"] for r in summary["tasks"]})}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenes", type=int, default=100)
    ap.add_argument("--size", default="64x64")
    ap.add_argument("--rounds", type=int, default=2, help="serial and --jobs 2 alternated this many times")
    args = ap.parse_args()
    print(f"{os.cpu_count()} CPUs; load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "scenes").mkdir()
        make_scenes(tmp / "scenes", args.scenes)
        results = {1: [], 2: []}
        for r in range(args.rounds):
            for jobs in (1, 2):
                res = timed_check(tmp / "scenes", tmp / f"out-{r}-{jobs}", args.size, jobs)
                results[jobs].append(res)
                print(f"round {r + 1}: --jobs {jobs}: {res['tasks']} checks at {args.size} in {res['wall']:.1f} s "
                      f"({res['wall'] / res['tasks'] * 1000:.0f} ms per check overall; a task "
                      f"{res['task_mean'] * 1000:.0f} ms inside its worker; {res['workers']} worker(s)); "
                      f"load {os.getloadavg()[0]:.2f}", flush=True)
    serial = statistics.median(r["wall"] for r in results[1])
    parallel = statistics.median(r["wall"] for r in results[2])
    print(f"median wall: serial {serial:.1f} s, --jobs 2 {parallel:.1f} s: {serial / parallel:.2f}x; "
          f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
