"""One task run in the process that holds the bpy: the CLI's own (--jobs 1) or a Dask worker's,
which imports bpy once and reuses it for every task it is given (each task starts from an empty
file of its own)."""
from __future__ import annotations

import json
import os
import threading
import time
from pathlib import Path

from .tasks import Task


def _row(task: Task, code: int, line: str, report: dict | None, seconds: float, attempts: int = 1,
         resumed: bool = False, worker: str | None = None) -> dict:
    o = (report or {}).get("overall", {})
    return {"task": task.to_dict(), "status": ("ok", "fail", "error")[code], "code": code,
            "method": (report or {}).get("method", task.method), "size": (report or {}).get("size"),
            "tolerance_255": (report or {}).get("tolerance_255"),
            "max_error_255": o.get("max_error_255"), "mean_error_255": o.get("mean_error_255"),
            "p99_error_255": o.get("p99_error_255"), "psnr": o.get("psnr"), "pixels": o.get("pixels"),
            "seconds": seconds, "report": str(Path(task.out) / "report.json") if report else None,
            "error": line[len("error: "):] if code == 2 else None, "line": line,
            "attempts": attempts, "resumed": resumed, "worker": worker}


def error_row(task: Task, reason: str, attempts: int) -> dict:
    return _row(task, 2, f"error: {task.input}: could not run: {reason}", None, None, attempts)


def resumed_row(task: Task, report: dict) -> dict:
    from ..checker import CheckResult

    result = CheckResult(report, bool(report["ok"]))
    return _row(task, 0 if result.ok else 1, result.summary() + " (resumed)", report, None, 0, resumed=True)


def _watchdog(seconds):
    """A task over --task-timeout ends its worker process (its nanny starts a new one), which the
    scheduler treats as a dead worker: the task is retried once elsewhere, then reported. A render
    stuck in C code that keeps the GIL also stops the worker's heartbeat: the scheduler's
    worker-ttl (distributed.scheduler.worker-ttl) removes that worker the same way."""
    timer = threading.Timer(seconds, os._exit, args=(70,))
    timer.daemon = True
    timer.start()
    return timer


def run_task(task: Task, timeout: float | None = None, worker: str | None = None) -> dict:
    from .. import checker

    t0 = time.perf_counter()
    timer = _watchdog(timeout) if timeout else None
    try:
        code, line, report = checker.check_task(task)
    finally:
        if timer is not None:
            timer.cancel()
    if report is not None:
        report["task"] = task.to_dict()
        checker.write_report(Path(task.out), report)
    return _row(task, code, line, report, time.perf_counter() - t0, worker=worker or f"pid {os.getpid()}")


def run_on_dask_worker(task: Task, timeout: float | None = None) -> dict:
    from distributed import get_worker

    worker = get_worker()
    if worker.state.nthreads != 1:  # one Blender per process, used from one thread
        return error_row(task, f"the Dask worker {worker.address} runs {worker.state.nthreads} threads; start "
                               "workers for checks with --nthreads 1 (one bpy each, used from one thread)", 1)
    return run_task(task, timeout, worker=worker.address)


def stored_report(task: Task, resume_dir, out_root) -> dict | None:
    """The report in resume_dir at this task's place (its folder relative to --out) if it was
    made for the same key (same scene content, method, engine, size, tolerance, version) and
    compared something; else None. A report from elsewhere is copied into --out with its images."""
    import shutil

    rel = Path(task.out).relative_to(out_root)
    stored = Path(resume_dir) / rel
    try:
        report = json.loads((stored / "report.json").read_text())
    except (OSError, ValueError):
        return None
    if not (isinstance(report, dict) and isinstance(report.get("task"), dict) and report["task"].get("key") == task.key
            and isinstance(report.get("ok"), bool) and report.get("overall", {}).get("pixels")):
        return None
    if stored.resolve() != Path(task.out).resolve():
        shutil.copytree(stored, task.out, dirs_exist_ok=True)
    return report
