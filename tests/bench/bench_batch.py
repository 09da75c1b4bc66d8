"""Batch checks, three parts (docs/benchmarks.md, "Batch checks"):

- jobs: 100 small scenes checked serially (--jobs 1, one process) and on two local Dask workers
  (--jobs 2), side by side in one run, each command timed whole from the shell's point of view
  (Python and bpy start-up included: paid once by the serial run, once per worker by --jobs 2,
  plus the cluster's start);
- overhead: what a task costs on top of its own check on each path: serial in the command's own
  process (no Dask) and through Dask (--scheduler to a `dask scheduler` with one warm
  `dask worker --nthreads 1`), measured as the slope of wall time over the number of tasks (runs of N and M
  tasks: start-up cancels) minus the mean time of a task inside its worker;
- sizes: the cost of one task as the scene grows (a sphere of 10^2 to 10^5 vertices) and as the
  image grows (64^2 to 1024^2 pixels), per stage (build, compile, render, reference), for sizing
  a cluster: tasks / workers x seconds per task.

    .venv/bin/python tests/bench/bench_batch.py [--part jobs,overhead,sizes] [--scenes 100] [--size 64x64]
        [--rounds 2]

The scenes are the bundled presets cycled, each with its own light colour (so each has its own
content hash). Prints wall times, ratios, the spread over rounds and the machine's load average
before and after (the machine may be shared: say so with the numbers).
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


def make_scenes(folder: Path, n: int) -> None:
    presets = sorted((ROOT / "presets" / "scenes").glob("*.json"))
    for i in range(n):
        d = json.loads(presets[i % len(presets)].read_text())
        for light in d.get("lights", []):
            light["diffuse"] = [0.5 + 0.5 * ((i * 37) % 100) / 100, 0.8, 1.0 - 0.3 * ((i * 13) % 10) / 10, 1.0]
        (folder / f"scene-{i:03d}.json").write_text(json.dumps(d))


def timed_check(scenes, out: Path, size: str | None, jobs: int, scheduler: str | None = None,
                expect: int = 0) -> dict:
    t = time.perf_counter()
    where = ["--scheduler", scheduler] if scheduler else ["--jobs", str(jobs)]
    sized = ["--size", size] if size else []
    inputs = [str(x) for x in scenes] if isinstance(scenes, list) else [str(scenes)]
    p = subprocess.run([sys.executable, "-m", "gl_lighting", "check", *inputs, *sized, "--out", str(out), *where],
                       capture_output=True, text=True)
    wall = time.perf_counter() - t
    summary = json.loads((out / "summary.json").read_text())
    if p.returncode != expect:
        sys.exit(f"--jobs {jobs} exited {p.returncode}: {p.stderr[-2000:]}")
    task = [r["seconds"] for r in summary["tasks"]]
    return {"jobs": jobs, "wall": wall, "task_mean": statistics.mean(task), "task_sum": sum(task),
            "tasks": len(task), "workers": len({r["worker"] for r in summary["tasks"]})}


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def spread(values) -> str:
    return f"median {statistics.median(values):.3f}, min {min(values):.3f}, max {max(values):.3f}"


def part_jobs(args) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "scenes").mkdir()
        make_scenes(tmp / "scenes", args.scenes)
        (tmp / "two").mkdir()
        make_scenes(tmp / "two", 2)
        results = {1: [], 2: []}
        for r in range(args.rounds):
            for jobs in (1, 2):
                two = timed_check(tmp / "two", tmp / f"two-{r}-{jobs}", args.size, jobs)
                print(f"round {r + 1}: --jobs {jobs}: 2 checks in {two['wall']:.1f} s (start-up and the cluster's "
                      f"start, about)", flush=True)
                res = timed_check(tmp / "scenes", tmp / f"out-{r}-{jobs}", args.size, jobs)
                results[jobs].append(res)
                print(f"round {r + 1}: --jobs {jobs}: {res['tasks']} checks at {args.size} in {res['wall']:.1f} s "
                      f"({res['wall'] / res['tasks'] * 1000:.0f} ms per check overall; a task "
                      f"{res['task_mean'] * 1000:.0f} ms inside its worker; {res['workers']} worker(s)); "
                      f"load {os.getloadavg()[0]:.2f}", flush=True)
    serial = statistics.median(r["wall"] for r in results[1])
    parallel = statistics.median(r["wall"] for r in results[2])
    ratios = [a["wall"] / b["wall"] for a, b in zip(results[1], results[2])]
    print(f"median wall: serial {serial:.1f} s, --jobs 2 {parallel:.1f} s: {serial / parallel:.2f}x "
          f"(per round: {', '.join(f'{r:.2f}x' for r in ratios)}); load {load()}")


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dask(*args, env):
    exe = Path(sys.executable).parent / "dask"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "dask"]
    return subprocess.Popen(cmd + list(args), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)


def part_overhead(args) -> None:
    """What a path adds to each task, with tasks that do no work: inputs that do not exist (each
    task fails at once, in its worker, with "no such file"). The slope of wall time from N to M
    such tasks (start-up cancels) is the path's own cost per task: the command's bookkeeping
    (the line, summary.json rewritten) for both, plus Dask's round trip (submit, run, result;
    the next task goes out when the last is back) for --scheduler and --jobs 2."""
    from distributed import Client

    small, big = 20, 200
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ, DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="0")
    procs = [_dask("scheduler", "--port", str(port), "--no-dashboard", env=env)]
    paths = {"serial (no Dask)": (1, None), "--jobs 2 (LocalCluster)": (2, None),
             "one dask worker (--scheduler)": (1, address)}
    rows = {name: [] for name in paths}
    try:
        time.sleep(2)
        procs.append(_dask("worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard", env=env))
        with Client(address, timeout="60s") as c:
            c.wait_for_workers(1, timeout=120)
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            missing = {n: [tmp / f"missing-{i:03d}.json" for i in range(n)] for n in (2, small, big)}
            timed_check(missing[2], tmp / "warm", None, 1, address, expect=2)  # the worker imports bpy once
            for r in range(args.rounds + 1):
                for name, (jobs, scheduler) in paths.items():
                    a = timed_check(missing[small], tmp / f"o-{r}-{small}", None, jobs, scheduler, expect=2)
                    b = timed_check(missing[big], tmp / f"o-{r}-{big}", None, jobs, scheduler, expect=2)
                    slope = (b["wall"] - a["wall"]) / (big - small)
                    rows[name].append(slope)
                    print(f"round {r + 1}: {name}: {small} empty tasks {a['wall']:.2f} s, {big} {b['wall']:.2f} s: "
                          f"{slope * 1000:.1f} ms per task; load {load()}", flush=True)
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
    for name, values in rows.items():
        print(f"{name}: per task {spread([v * 1000 for v in values])} ms")


def sized_scene(folder: Path, name: str, slices: int, stacks: int, viewport: int) -> None:
    d = json.loads((ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json").read_text())
    d["objects"][0]["mesh"] = {"sphere": {"radius": 1.0, "slices": slices, "stacks": stacks}}
    d["viewport"] = [viewport, viewport]
    (folder / f"{name}.json").write_text(json.dumps(d))


def part_sizes(args) -> None:
    """One serial run over scenes of growing mesh (at 128x128) and growing image (the 20x16 sphere,
    the preset's own), each variant three times; the task's seconds and its stages from the reports."""
    from gl_lighting.core.meshes import mesh_size

    meshes = [(16, 12), (64, 48), (256, 192), (512, 384)]
    images = [64, 256, 1024]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "s").mkdir()
        variants = {}
        for copy in range(3):  # interleaved: a slow minute of the shared machine hits every variant
            for sl, st in meshes:
                name = f"mesh-{sl}x{st}-{copy}"
                sized_scene(tmp / "s", name, sl, st, 128)
                variants.setdefault(("mesh", sl, st), []).append(name)
            for px in images:
                name = f"image-{px}-{copy}"
                sized_scene(tmp / "s", name, 20, 16, px)
                variants.setdefault(("image", px), []).append(name)
        timed_check(tmp / "s", tmp / "o", None, 1)
        for key, names in variants.items():
            reports = [json.loads((tmp / "o" / n / "report.json").read_text()) for n in names]
            total = [sum(v for k, v in r["seconds"].items() if k != "import_bpy") for r in reports]
            stages = {k: statistics.median(r["seconds"][k] for r in reports)
                      for k in ("build", "compile", "render", "read", "reference", "compare", "write")}
            if key[0] == "mesh":
                v, t = mesh_size("mesh", {"sphere": {"radius": 1.0, "slices": key[1], "stacks": key[2]}})
                what = f"sphere {key[1]}x{key[2]} ({v} vertices, {t} triangles) at 128x128"
            else:
                what = f"sphere 20x16 at {key[1]}x{key[1]}"
            print(f"{what}: task {spread(total)} s; " + ", ".join(f"{k} {v:.3f}" for k, v in stages.items()),
                  flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--part", default="jobs,overhead,sizes")
    ap.add_argument("--scenes", type=int, default=100)
    ap.add_argument("--size", default="64x64")
    ap.add_argument("--rounds", type=int, default=2, help="each comparison alternated this many times")
    args = ap.parse_args()
    print(machine_line(), flush=True)
    for part in args.part.split(","):
        print(f"--- {part}", flush=True)
        {"jobs": part_jobs, "overhead": part_overhead, "sizes": part_sizes}[part](args)
    print(machine_line("end"))


if __name__ == "__main__":
    main()
