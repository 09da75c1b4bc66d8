"""Running a check's tasks: in this process one after another (--jobs 1, no Dask), on N local
worker processes (--jobs N, a dask.distributed LocalCluster), or on a running Dask scheduler
(--scheduler ADDRESS). Each worker process imports bpy once and keeps it for every task it runs.
Results are shown and recorded as they arrive, in whatever order they finish.

A worker that dies (a crash in Blender, a kill, the out-of-memory killer) or runs a task past
--task-timeout costs that task only: it is submitted once more, so it runs on another worker
(a killed worker's nanny starts a new process), and if that attempt dies too the task is
reported as could not run, with the reason; every other result stands."""
from __future__ import annotations

import sys
import tempfile
import time
import uuid
from pathlib import Path

from ..checker import CheckError, one_line, parse_size, prepare_out
from ..core import parallel
from . import outputs
from .progress_bar import Progress
from .tasks import make_tasks, scene_files_ignoring_frames
from .worker import error_row, resumed_row, run_on_dask_worker, run_task, stored_report

DEFAULT_TASK_TIMEOUT = 600.0  # seconds; a small scene checks in well under a second once bpy is up


def main(args) -> int:
    t0 = time.perf_counter()
    try:
        size = parse_size(args.size) if args.size else None
        tasks = make_tasks(args, size)
        if args.jobs < 1:
            raise CheckError(f"--jobs = {args.jobs}: must be at least 1")
        timeout = DEFAULT_TASK_TIMEOUT if args.task_timeout is None else args.task_timeout
        if not timeout >= 0:
            raise CheckError(f"--task-timeout = {args.task_timeout}: must be a number of seconds >= 0 (0: none)")
        if args.resume is not None and not Path(args.resume).is_dir():
            raise CheckError(f"--resume = {str(args.resume)!r}: is not a folder (give the --out of an earlier run)")
        if args.junit is not None:
            _writable("--junit", Path(args.junit))
        if len(tasks) > 1:
            prepare_out(args.out)
    except CheckError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for name in scene_files_ignoring_frames(args, tasks):
        print(f"note: {name}: a scene file is one GL frame (nothing in it is animated): checked once, "
              "not per --frames", file=sys.stderr)
    several = len(tasks) > 1
    rows = []
    runner = {"jobs": args.jobs if args.scheduler is None else None, "scheduler": args.scheduler}

    summary = outputs.SummaryWriter(args.out, runner, len(tasks)) if several else None
    progress = Progress(len(tasks), enabled=not getattr(args, "no_progress", False))

    def emit(task, row):
        row["index"] = task.index
        rows.append(row)
        prefix = f"[{len(rows)}/{len(tasks)}] " if several else ""
        progress.line(prefix + row["line"], sys.stderr if row["code"] == 2 else sys.stdout)
        if summary is not None:
            summary.add(row)

    try:
        _run(tasks, args, timeout, emit, rows)
    finally:  # an interrupted run (Ctrl-C) still records every result that arrived
        progress.close()
        if summary is not None and summary.rows and len(summary.rows) < len(tasks):
            summary.flush()
    if several:
        c = outputs.counts(rows)
        print(f"{c['ok']} within tolerance, {c['fail']} beyond, {c['error']} could not run")
    if args.junit is not None:
        outputs.write_junit(args.junit, rows, time.perf_counter() - t0)
    return max(r["code"] for r in rows)


def _run(tasks, args, timeout, emit, rows) -> None:
    """Resumed rows first, then the rest serially in this process or on Dask."""
    pending = []
    for task in tasks:
        report = stored_report(task, args.resume, args.out) if args.resume is not None else None
        if report is not None:
            emit(task, resumed_row(task, report))
        else:
            pending.append(task)
    if pending and args.scheduler is None and args.jobs == 1:
        for task in pending:
            emit(task, run_task(task))
    elif pending:
        try:
            run_dask(pending, args.jobs, args.scheduler, timeout or None, emit)
        except CheckError as e:
            print(f"error: {e}", file=sys.stderr)
            for task in pending:
                if task.index not in {r["index"] for r in rows}:
                    emit(task, error_row(task, str(e), 0))


def _writable(option: str, path: Path) -> None:
    """Refused before any rendering, not after the whole run."""
    if path.is_dir():
        raise CheckError(f"{option} = {str(path)!r}: is a directory; give a file name, e.g. junit.xml")
    try:
        with tempfile.NamedTemporaryFile(dir=path.parent or ".", prefix=f".{path.name}."):
            pass
    except OSError as e:
        raise CheckError(f"{option} = {str(path)!r}: cannot be written: {e.strerror or e}") from None


def run_dask(tasks, jobs, scheduler, timeout, emit) -> None:
    """Submits every task and hands each result to emit(task, row) as it finishes. The run's
    own LocalCluster gets allowed-failures 0, so a worker's death is never retried behind our
    back and the one retry is this function's; a scheduler started for these runs should be
    too (DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES=0), else Dask adds its own retries."""
    try:
        import dask
        from distributed import Client, LocalCluster, as_completed
    except ImportError as e:
        raise CheckError(f"--jobs/--scheduler need dask.distributed: pip install 'gl-lighting[dask]' ({e})") from None
    import logging

    # forkserver: the local workers and their nannies are forked from a server that has imported
    # distributed once, not each started as a fresh interpreter (spawn, Dask's default): the
    # LocalCluster of 2 starts in 2.2 s instead of 4.0-4.4 s on the loaded 2-core machine. bpy is
    # never imported before a fork (each worker imports its own, in its task thread: warmup.py).
    config = {"distributed.scheduler.allowed-failures": 0, "distributed.scheduler.worker-saturation": 1.0,
              "distributed.worker.multiprocessing-method": "forkserver"}
    with dask.config.set(config):
        if scheduler is not None:
            try:
                client = Client(scheduler, timeout="20s")
            except OSError as e:
                raise CheckError(f"--scheduler = {scheduler!r}: cannot connect: {one_line(e)}") from None
            cluster = None
        else:
            # each worker's Blender and reference get their share of the cores: with a thread per
            # core each, two workers fought over both cores and --jobs 2 ran no faster than one
            env = {parallel.THREADS_ENV: str(parallel.share_of_cores(jobs))}
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR, env=env)
            client = Client(cluster)
        try:
            _stream(client, tasks, timeout, emit, as_completed)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


def _stream(client, tasks, timeout, emit, as_completed) -> None:
    """At most one task per worker thread is out at a time (refilled as results come in, so
    workers that join or leave are used as they are): a worker that dies holds only the task it
    was running, whatever the scheduler's queuing settings."""
    from .warmup import ImportBpy

    client.register_plugin(ImportBpy())
    run = uuid.uuid4().hex[:8]  # keys unique on a scheduler shared by several runs
    meta = {}
    done = as_completed()
    waiting = [(task, 1) for task in tasks]

    def refill():
        slots = max(1, sum(client.nthreads().values())) - len(meta)
        while waiting and slots > 0:
            task, attempt = waiting.pop(0)
            f = client.submit(run_on_dask_worker, task, timeout, key=f"gl-check-{run}-{task.index}-{attempt}",
                              pure=False)
            meta[f.key] = (task, attempt)
            done.add(f)
            slots -= 1

    refill()
    for f in done:
        task, attempt = meta.pop(f.key)
        refill()  # the freed thread's next task goes out before this result is fetched: no idle round trip
        try:
            row = f.result()
        except Exception as e:  # KilledWorker (the worker died or hung past --task-timeout), or a lost connection
            reason = f"{type(e).__name__}: {one_line(e) or 'no message'}"
            f.release()
            if attempt == 1:
                waiting.insert(0, (task, 2))  # out at the next free thread
                refill()
                continue
            limit = f" or ran it past --task-timeout {timeout:g} s" if timeout else ""
            row = error_row(task, f"its worker died{limit} on both attempts (the task was retried once); {reason}",
                            attempt)
        f.release()
        row["attempts"] = attempt
        emit(task, row)
