"""Frames of a trace, as apitrace counts them: a frame ends at SwapBuffers, or, in a trace
with no SwapBuffers (a single-buffered program), at glFlush or glFinish."""
from __future__ import annotations

import re

from . import TraceError

SWAP = re.compile(r"^(glXSwapBuffers|wglSwapBuffers|eglSwapBuffers|CGLFlushDrawable|wglSwapLayerBuffers)$")
DRAWS = re.compile(r"^(glBegin|glDraw|glMultiDraw|glCallList|glEvalMesh|glRect|glBitmap|glArrayElement|glClear$)")


def frame_ends(calls) -> list[int]:
    """Indices into `calls` of each frame's last call. Calls after the last SwapBuffers make
    a last, unfinished frame only if they draw (a program killed mid-frame); the context
    teardown after a program's last frame is no frame."""
    swap = [i for i, c in enumerate(calls) if SWAP.match(c.name)]
    ends = swap or [i for i, c in enumerate(calls) if c.name in ("glFlush", "glFinish")]
    tail = range(ends[-1] + 1 if ends else 0, len(calls))
    if not ends or (len(tail) and any(DRAWS.match(calls[i].name) for i in tail)):
        ends.append(len(calls) - 1)
    return ends


def select(calls, frame: int | None, call_no: int | None) -> tuple[int, int, int]:
    """(frame number, index of its first call, index of its last call) in `calls`."""
    ends = frame_ends(calls)
    starts = [0] + [e + 1 for e in ends[:-1]]
    if call_no is not None:
        numbers = [c.no for c in calls]
        if call_no < 0 or call_no > numbers[-1]:
            raise TraceError(f"--call {call_no}: the trace's calls are numbered {numbers[0]} to {numbers[-1]}")
        idx = max(i for i, n in enumerate(numbers) if n <= call_no)
        f = next(k for k, e in enumerate(ends) if e >= idx)
        if frame is not None and frame != f:
            raise TraceError(f"--call {call_no} is in frame {f}, not --frame {frame}")
        return f, starts[f], idx
    if frame is not None:
        if not 0 <= frame < len(ends):
            raise TraceError(f"--frame {frame}: the trace has {len(ends)} frame{'s' if len(ends) != 1 else ''} "
                             f"(0 to {len(ends) - 1})")
        return frame, starts[frame], ends[frame]
    for f, (s, e) in enumerate(zip(starts, ends)):
        if any(DRAWS.match(calls[i].name) and calls[i].name != "glClear" for i in range(s, e + 1)):
            return f, s, e
    raise TraceError(f"no frame of the trace draws anything ({len(ends)} frames)")
