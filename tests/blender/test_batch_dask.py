"""check on Dask: --jobs 2 on a LocalCluster, and --scheduler on a real `dask scheduler` with two
`dask worker` processes on localhost, one killed in the middle of a batch. Every result must
arrive exactly once and equal the serial run's. Small scenes and sizes keep them to seconds."""
import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from blender_helpers import require_bpy
from report_schema import strict_load

require_bpy()
distributed = pytest.importorskip("distributed", reason="the Dask tests need dask.distributed (the 'dask' extra)")

ROOT = Path(__file__).resolve().parents[2]
SCENES = sorted((ROOT / "presets" / "scenes").glob("redbook-5-*.json"))[:4]


def cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "gl_lighting", "check", *map(str, args)], capture_output=True,
                          text=True, timeout=300, **kw)


def figures(out):
    rows = strict_load(Path(out) / "summary.json")["tasks"]
    return {(Path(r["task"]["input"]).name, r["task"]["method"]): (r["status"], r["max_error_255"], r["pixels"])
            for r in rows}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    p = cli(*SCENES, "--method", "smooth,pixel", "--size", "40x40", "--out", out)
    assert p.returncode == 0, p.stderr
    return figures(out)


def test_jobs_2_matches_the_serial_run(tmp_path, serial):
    p = cli(*SCENES, "--method", "smooth,pixel", "--size", "40x40", "--out", tmp_path, "--jobs", "2")
    assert p.returncode == 0, p.stderr
    lines = [line for line in p.stdout.splitlines() if line.startswith("[")]
    assert sorted(int(line[1:line.index("/")]) for line in lines) == list(range(1, 9))
    assert figures(tmp_path) == serial
    workers = {r["worker"] for r in strict_load(tmp_path / "summary.json")["tasks"]}
    assert len(workers) == 2  # both workers took tasks


def _dask(*args, env):
    exe = Path(sys.executable).parent / "dask"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "dask"]
    return subprocess.Popen(cmd + list(args), env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)


@contextlib.contextmanager
def local_cluster(tmp_path, **config):
    """A scheduler and two single-thread workers (each under its nanny, which restarts a killed
    worker), configured as docs/batch.md says to start one for these runs: no retries of the
    scheduler's own (the run retries once)."""
    env = dict(os.environ, DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="0",
               **{f"DASK_DISTRIBUTED__SCHEDULER__{k.upper()}": v for k, v in config.items()})
    sched_file = tmp_path / "scheduler.json"
    procs = [_dask("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                   "--scheduler-file", str(sched_file), env=env)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        for _ in range(2):
            procs.append(_dask("worker", "--scheduler-file", str(sched_file), "--nthreads", "1", "--nworkers", "1",
                               "--no-dashboard", "--host", "127.0.0.1", env=env))
        client = distributed.Client(scheduler_file=str(sched_file), timeout="30s")
        client.wait_for_workers(2, timeout=60)
        try:
            yield client, json.loads(sched_file.read_text())["address"]
        finally:
            client.close()
    finally:
        for p in procs:
            for sig in (signal.SIGCONT, signal.SIGTERM):  # a stopped worker takes SIGTERM once continued
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(p.pid, sig)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)


def _batch_with_a_fault(tmp_path, client, address, fault):
    """Runs the batch on the scheduler; once a result is in, fault(pid) on a worker that is
    running a task. Returns (the run's result lines, summary rows, the faulted worker)."""
    out = tmp_path / "out"
    run = subprocess.Popen([sys.executable, "-m", "gl_lighting", "check", *map(str, SCENES), "--method", "smooth,pixel",
                            "--size", "40x40", "--out", str(out), "--scheduler", address],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = run.stdout.readline()  # one result in: the batch is under way
    assert first.startswith("[1/8] ok"), first + run.stderr.read()
    faulted = None
    deadline = time.monotonic() + 60
    while faulted is None and time.monotonic() < deadline:
        busy = [w for w, keys in client.processing().items() if keys]
        if busy:
            fault(client.run(os.getpid, workers=busy[:1])[busy[0]])
            faulted = busy[0]
        time.sleep(0.01)
    assert faulted, "no worker was busy"
    rest, err = run.communicate(timeout=300)
    assert run.returncode == 0, err
    lines = [first] + [line for line in rest.splitlines() if line.startswith("[")]
    assert sorted(int(line[1:line.index("/")]) for line in lines) == list(range(1, 9))  # each result once
    rows = strict_load(out / "summary.json")["tasks"]
    assert sorted(r["task"]["input"] for r in rows) == sorted(
        os.path.relpath(s, out) for s in SCENES for _ in range(2))
    return out, rows, faulted


def test_a_worker_killed_mid_batch_costs_nothing(tmp_path, serial):
    with local_cluster(tmp_path) as (client, address):
        # the worker process itself: its nanny starts another
        out, rows, killed = _batch_with_a_fault(tmp_path, client, address, lambda pid: os.kill(pid, signal.SIGKILL))
    assert figures(out) == serial
    retried = [r for r in rows if r["attempts"] == 2]
    assert len(retried) == 1 and retried[0]["worker"] != killed


def test_a_hung_worker_costs_nothing(tmp_path, serial):
    """SIGSTOP: the worker neither finishes nor answers; the scheduler drops it after worker-ttl."""
    with local_cluster(tmp_path, worker_ttl="5s") as (client, address):
        out, rows, hung = _batch_with_a_fault(tmp_path, client, address, lambda pid: os.kill(pid, signal.SIGSTOP))
    assert figures(out) == serial
    retried = [r for r in rows if r["attempts"] == 2]
    assert len(retried) == 1 and retried[0]["worker"] != hung


def test_a_task_past_the_timeout_is_retried_once_then_reported(tmp_path):
    """--task-timeout ends the worker running it; the retry overruns too: could not run, the rest stand."""
    big = json.loads(SCENES[0].read_text())
    big["viewport"] = [2048, 2048]  # seconds of reference and Blender time, well past the 2.5 s limit
    (tmp_path / "big.json").write_text(json.dumps(big))
    p = cli(tmp_path / "big.json", *SCENES[:2], "--method", "pixel", "--out", tmp_path / "out", "--jobs", "2",
            "--task-timeout", "2.5")
    assert p.returncode == 2, p.stderr
    rows = {Path(r["task"]["input"]).name: r for r in strict_load(tmp_path / "out" / "summary.json")["tasks"]}
    assert rows["big.json"]["status"] == "error" and rows["big.json"]["attempts"] == 2
    assert "ran it past --task-timeout 2.5 s on both attempts" in rows["big.json"]["error"]
    assert "big.json: could not run" in p.stderr
    assert [rows[s.name]["status"] for s in SCENES[:2]] == ["ok", "ok"]
