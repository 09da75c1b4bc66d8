"""A run's own files: summary.json (one row per task, rewritten as results arrive, at most once a
second and always after the last, so a run cut short keeps what it computed) and JUnit XML (one test case per scene x method x engine x frame),
the format CI systems display."""
from __future__ import annotations

import json
import time
import xml.etree.ElementTree as ET
from pathlib import Path

from ..checker import strict
from ..core import imageio
from ..reporting import FORMAT_VERSION, relative, versions


def counts(rows) -> dict:
    return {"tasks": len(rows), "ok": sum(r["code"] == 0 for r in rows), "fail": sum(r["code"] == 1 for r in rows),
            "error": sum(r["code"] == 2 for r in rows)}


def shown_row(row, out) -> dict:
    """A row as summary.json holds it: paths relative to `out` (where summary.json goes)."""
    r = {k: v for k, v in row.items() if k != "index"}
    r["task"] = dict(r["task"], input=relative(r["task"]["input"], out))
    if r["report"]:
        r["report"] = relative(r["report"], out)
    return strict(r)


def summary(rows, out, runner: dict, complete: bool, shown=None) -> dict:
    """rows in task order; `shown`: their shown_row()s, by index, if already made."""
    ordered = sorted(rows, key=lambda r: r["index"])
    tasks = [shown[r["index"]] if shown is not None else shown_row(r, out) for r in ordered]
    return {"format_version": FORMAT_VERSION, "kind": "summary", "versions": versions(), "complete": complete,
            "runner": runner, "counts": counts(rows), "tasks": tasks}


def write_summary(out, rows, runner, complete, shown=None) -> Path:
    path = Path(out) / "summary.json"
    data = json.dumps(strict(summary(rows, out, runner, complete, shown)), indent=2, allow_nan=False) + "\n"
    imageio.write_atomic(path, data.encode())
    return path


class SummaryWriter:
    """summary.json kept up to date as results arrive: each row shown once (its paths resolved
    once), the file rewritten at most every `every` seconds and always once the run is complete.
    Rewriting all N rows after each of N results cost O(N^2): 16 ms a task at 200 tasks, more
    than a small check's own render."""

    def __init__(self, out, runner: dict, total: int, every: float = 1.0):
        self.out, self.runner, self.total, self.every = out, runner, total, every
        self.rows, self.shown, self.written = [], {}, None

    def add(self, row) -> None:
        self.rows.append(row)
        self.shown[row["index"]] = shown_row(row, self.out)
        complete = len(self.rows) == self.total
        now = time.monotonic()
        if complete or self.written is None or now - self.written >= self.every:
            write_summary(self.out, self.rows, self.runner, complete, self.shown)
            self.written = now

    def flush(self) -> None:
        """What arrived since the last write (a run that ends before its last task)."""
        write_summary(self.out, self.rows, self.runner, len(self.rows) == self.total, self.shown)


def _figures(r) -> str:
    def f(v, digits=4):
        return "n/a" if v is None else f"{v:.{digits}f}"
    return (f"max {f(r['max_error_255'])}/255 (tolerance {r['tolerance_255']}), mean {f(r['mean_error_255'], 5)}, "
            f"p99 {f(r['p99_error_255'])}, psnr {f(r['psnr'], 2) if r['psnr'] is not None else 'inf'} dB, "
            f"{r['pixels']} interior pixels")


def write_junit(path, rows, seconds: float) -> None:
    """<testsuite name="gl_lighting check">: classname = the input, name = method engine [frame];
    beyond tolerance is a <failure> carrying the figures, could not run an <error> with the reason."""
    rows = sorted(rows, key=lambda r: r["index"])
    c = counts(rows)
    suites = ET.Element("testsuites", name="gl_lighting check", tests=str(c["tasks"]), failures=str(c["fail"]),
                        errors=str(c["error"]), time=f"{seconds:.3f}")
    suite = ET.SubElement(suites, "testsuite", name="gl_lighting check", tests=str(c["tasks"]),
                          failures=str(c["fail"]), errors=str(c["error"]), skipped="0", time=f"{seconds:.3f}")
    for r in rows:
        t = r["task"]
        name = f"{r['method'] or t['method'] or 'default'} {t['engine']}"
        if t.get("frame") is not None:
            name += f" frame {t['frame']}"
        case = ET.SubElement(suite, "testcase", classname=t["input"], name=name,
                             time=f"{r['seconds'] or 0:.3f}")
        if r["code"] == 1:
            ET.SubElement(case, "failure", message=f"beyond tolerance: {_figures(r)}",
                          type="beyond_tolerance").text = r["line"]
        elif r["code"] == 2:
            ET.SubElement(case, "error", message=r["error"], type="could_not_run").text = r["line"]
        elif r["resumed"]:
            ET.SubElement(case, "system-out").text = "resumed: " + r["line"]
        else:
            ET.SubElement(case, "system-out").text = r["line"]
    ET.indent(suites)
    imageio.write_atomic(Path(path), ET.tostring(suites, encoding="utf-8", xml_declaration=True) + b"\n")
