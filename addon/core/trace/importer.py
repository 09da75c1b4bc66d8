"""One frame of a trace into a scene file: `python -m gl_lighting import-trace`."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from . import TraceError, frames, writer
from .dump import Blobs, read_calls
from .machine import Machine


@dataclass
class Result:
    frame: int
    first_call: int
    last_call: int
    counts: dict
    left: object  # LeftOut
    scene: dict
    draws: list  # machine.Draw, as written (one object each)

    def summary(self, out) -> str:
        c = self.counts
        return (f"frame {self.frame} (calls {self.first_call}-{self.last_call}): {c['draws']} draws, "
                f"{c['triangles']} triangles, {c['lights']} lights, {c['states']} states -> {out}; "
                f"{self.left.summary()}")


def import_frame(trace: str | Path, frame: int | None = None, call: int | None = None) -> Result:
    trace = Path(trace)
    calls = read_calls(trace)
    f, start, end = frames.select(calls, frame, call)
    blobs = Blobs(trace, calls[end].no) if any("blob(" in c.rest for c in calls[:end + 1]) else None
    try:
        m = Machine(blobs)
        for i in range(end + 1):
            if i == start:
                m.recording = True
            try:
                m.execute(calls[i])
            except TraceError:
                raise
            except (ValueError, TypeError, KeyError, IndexError) as e:  # a call whose arguments GL would refuse
                c = calls[i]
                raise TraceError(f"call {c.no} {c.name}: cannot be replayed ({type(e).__name__}: {e})") from e
    finally:
        if blobs is not None:
            blobs.close()
    draws = writer.compatible(m.draws, m.left)
    if not draws:
        raise TraceError(f"frame {f} (calls {calls[start].no}-{calls[end].no}) draws no filled primitive "
                         f"({m.left.summary()})")
    clear = m.frame_clear if m.frame_clear is not None else m.clear_color
    data, counts = writer.scene_dict(draws, clear, f"{trace.name}, frame {f}, calls {calls[start].no}-{calls[end].no}")
    return Result(f, calls[start].no, calls[end].no, counts, m.left, data, draws)


def import_to_file(trace, out, frame=None, call=None) -> Result:
    out = Path(out)
    if not out.parent.is_dir():
        raise TraceError(f"--out {out}: the folder {out.parent} does not exist")
    if out.is_dir():
        raise TraceError(f"--out {out}: is a folder, not a file")
    result = import_frame(trace, frame, call)
    try:
        writer.write_atomic(result.scene, out)
    except OSError as e:
        raise TraceError(f"--out {out}: cannot be written ({e.strerror})") from None
    return result
