"""summary.json during a run: the first result is written at once, later ones at most every
`every` seconds, the last always, and flush() writes what arrived (an interrupted run); rows in
task order with paths relative to --out. No bpy: rows as a task that could not run makes them."""
import json
from pathlib import Path

from gl_lighting.batch.outputs import SummaryWriter
from gl_lighting.batch.tasks import Task
from gl_lighting.batch.worker import error_row


def task(i, out):
    return Task(i, str(out / f"in-{i}.json"), str(out / f"in-{i}"), None, "cycles", None, None, "gl", False,
                f"key{i}")


def row(i, out):
    r = error_row(task(i, out), "no such file", 1)
    r["index"] = i
    return r


def read(out):
    return json.loads((out / "summary.json").read_text())


def test_throttled_and_complete(tmp_path):
    w = SummaryWriter(tmp_path, {"jobs": 1, "scheduler": None}, total=3, every=3600.0)
    w.add(row(2, tmp_path))
    s = read(tmp_path)
    assert not s["complete"] and [r["task"]["input"] for r in s["tasks"]] == ["in-2.json"]
    w.add(row(0, tmp_path))  # within the interval: not written yet
    assert len(read(tmp_path)["tasks"]) == 1
    w.flush()  # what an interrupted run does
    assert [r["task"]["input"] for r in read(tmp_path)["tasks"]] == ["in-0.json", "in-2.json"]
    w.add(row(1, tmp_path))  # the last: always written
    s = read(tmp_path)
    assert s["complete"] and s["counts"] == {"tasks": 3, "ok": 0, "fail": 0, "error": 3}
    assert [r["task"]["input"] for r in s["tasks"]] == ["in-0.json", "in-1.json", "in-2.json"]
    assert all(r["error"].endswith("could not run: no such file") and "index" not in r for r in s["tasks"])
    assert Path(tmp_path / s["tasks"][0]["task"]["input"]).name == "in-0.json"
