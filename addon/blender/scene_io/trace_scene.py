"""A frame of an apitrace capture as a Scene for the Blender import (File ▸ Import ▸ GL Trace).

bpy-free. The frame is read by the core's trace import (core/trace/importer.py, the same as
`import-trace`) and turned into the Scene the command's file would load as (encoded and parsed
in memory, so every check of the scene loader runs and no file is written). Two things a trace
holds differently from a hand-written scene file are then given in the form the Blender
import builds, without changing what GL draws:

- the projection: GLU's gluPerspective and the program's glFrustum/glOrtho reach the trace as
  matrices (glMultMatrixd), while the Blender import culls faces only under a projection it
  knows to be a glFrustum or glOrtho (draw_state_io.check_top_level). A matrix that
  space_mapping.frustum_of reads as one, and that the glFrustum/glOrtho of those values gives
  back (within 1e-12 of its largest entry), is passed as that glFrustum/glOrtho; any other
  matrix is left as it is (and culling under it stays refused).
- triangles that repeat a vertex (GLU's and GLUT's fans and strips emit them at the poles):
  they have zero area, so GL's polygon rasterisation (§3.5.1) produces no fragment of them,
  and a Blender face cannot repeat a vertex. They are not built, and counted in the summary.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...core import scene as core_scene
from ...core.trace import TraceError, writer
from ...core.trace import importer as trace_importer
from ...core.transforms import frustum, ortho
from .space_mapping import UnsupportedError, frustum_of


@dataclass
class TraceFrame:
    scene: core_scene.Scene
    result: trace_importer.Result  # what the core import read (counts, left out, draws)
    zero_area: int  # triangles repeating a vertex, not built
    projection: str  # "frustum", "ortho" or "matrix": how the projection is given to the import

    def summary(self, into: str) -> str:
        """One line, as `import-trace` prints it: the frame, draws, triangles, lights, states, and
        everything left out with counts and the first call of each."""
        r, c = self.result, self.result.counts
        zero = f" ({self.zero_area} of zero area not built: GL draws no pixel of them)" if self.zero_area else ""
        return (f"frame {r.frame} (calls {r.first_call}-{r.last_call}): {c['draws']} draws, {c['triangles']} "
                f"triangles{zero}, {c['lights']} lights, {c['states']} states -> {into}; {r.left.summary()}")


def _known_projection(matrix) -> tuple[str, list] | None:
    """("frustum" | "ortho", [l, r, b, t, n, f]) when `matrix` is exactly that glFrustum/glOrtho."""
    m = np.asarray(matrix, dtype=float)
    try:
        with np.errstate(all="ignore"):
            f = frustum_of(m)
    except UnsupportedError:
        return None
    values = [f.left, f.right, f.bottom, f.top, f.near, f.far]
    if not np.isfinite(values).all():
        return None
    rebuilt = (ortho if f.ortho else frustum)(*values)
    if np.abs(rebuilt - m).max() > 1e-12 * max(1.0, np.abs(m).max()):
        return None
    return ("ortho" if f.ortho else "frustum"), [float(v) for v in values]


def _drop_zero_area(data: dict) -> tuple[int, list[int]]:
    """Triangles repeating a vertex removed from each inline mesh, in place; (how many, the
    indices of objects left with no triangle)."""
    dropped, empty = 0, []
    for i, obj in enumerate(data["objects"]):
        mesh = obj["mesh"]["inline"]
        tris = np.asarray(mesh["triangles"], dtype=np.int64).reshape(-1, 3)
        bad = (tris[:, 0] == tris[:, 1]) | (tris[:, 1] == tris[:, 2]) | (tris[:, 0] == tris[:, 2])
        if bad.any():
            dropped += int(bad.sum())
            mesh["triangles"] = tris[~bad]
            if not len(mesh["triangles"]):
                empty.append(i)
    return dropped, empty


def load_frame(trace: str | Path, frame: int | None = None, call: int | None = None) -> TraceFrame:
    """The frame of `trace` (default: the first that draws; `call`: up to that call) as a Scene.
    TraceError for what the trace import refuses (its message says what and where)."""
    result = trace_importer.import_frame(trace, frame, call)
    data = dict(result.scene, objects=[dict(o, mesh={"inline": dict(o["mesh"]["inline"])})
                                       for o in result.scene["objects"]])
    zero, empty = _drop_zero_area(data)
    if empty:  # an object of zero-area triangles only draws nothing
        data["objects"] = [o for i, o in enumerate(data["objects"]) if i not in set(empty)]
        if not data["objects"]:
            raise TraceError(f"frame {result.frame}: every triangle it draws has zero area (GL draws no pixel)")
    kind = "matrix"
    proj = data.get("projection", {})
    if "matrix" in proj:
        known = _known_projection(proj["matrix"])
        if known is not None:
            kind = known[0]
            data["projection"] = {kind: known[1]}
    else:
        kind = next(iter(proj), "matrix")
    scene = core_scene.scene_from_dict(json.loads(writer.encode(data)))  # every check of the loader
    return TraceFrame(scene, result, zero, kind)
