"""Evaluator calls (GL 2.1 §5.1): glMap1/glMap2, glMapGrid, glEvalCoord, glEvalPoint,
glEvalMesh, evaluated by evaluators.py. A mixin of machine.Machine."""
from __future__ import annotations

import numpy as np

from . import evaluators as evl


class EvalCalls:
    # --- evaluators (§5.1) ---
    def _glMap1f(self, call):
        got = evl.map_from_call(call)
        if got:
            target, m = got
            (self.maps1 if call.name.startswith("glMap1") else self.maps2)[target] = m

    _glMap1d = _glMap2f = _glMap2d = _glMap1f

    def _glMapGrid1f(self, call):
        un, u1, u2 = list(call.args.values())
        self.grid1 = (int(un), float(u1), float(u2))

    _glMapGrid1d = _glMapGrid1f

    def _glMapGrid2f(self, call):
        un, u1, u2, vn, v1, v2 = list(call.args.values())
        self.grid2 = (int(un), float(u1), float(u2), int(vn), float(v1), float(v2))

    _glMapGrid2d = _glMapGrid2f

    def eval_points(self, coords: np.ndarray):
        """(positions (K, 4), normals (K, 3), colours (K, 4) or None) of EvalCoord at each row
        of `coords` ((K, 1) or (K, 2)), or None without an enabled vertex map (§5.1)."""
        e = self.enabled
        two = coords.shape[1] == 2
        maps, prefix = (self.maps2, "GL_MAP2_") if two else (self.maps1, "GL_MAP1_")

        def active(kind):
            return maps.get(prefix + kind) if prefix + kind in e else None

        def value(m):
            return evl.eval2(m, coords[:, 0], coords[:, 1]) if two else evl.eval1(m, coords[:, 0])

        vmap = active("VERTEX_4") or active("VERTEX_3")
        if vmap is None:
            return None
        k = len(coords)
        cmap = active("COLOR_4")
        colors = value(cmap) if cmap is not None else None
        if two and "GL_AUTO_NORMAL" in e:
            p, pu, pv = evl.eval2(vmap, coords[:, 0], coords[:, 1], derivatives=True)
            normals = evl.auto_normal(p, pu, pv)
        else:
            p = value(vmap)
            nmap = active("NORMAL")
            normals = value(nmap) if nmap is not None else np.tile(self.lt.normal, (k, 1))
        pos = p if p.shape[1] == 4 else np.hstack([p, np.ones((k, 1))])
        return pos, normals, colors

    def eval_coord(self, call, coords):
        got = self.eval_points(np.array([coords], dtype=float))
        if got is None:
            return  # no vertex map enabled: EvalCoord does nothing (§5.1)
        pos, normals, colors = got
        color = self.lt.color
        saved = (self.lt.color, self.lt.material, self.lt.material_version, self.cm_fresh)
        if colors is not None:
            color = tuple(float(x) for x in colors[0])
            self.set_color(color)
        self.vertex(tuple(pos[0]), tuple(normals[0]), color, call)
        if colors is not None:  # the evaluated colour is not the current colour afterwards
            self.lt.color, self.lt.material, self.lt.material_version, self.cm_fresh = saved

    def _glEvalMesh2(self, call):
        """§5.1 defines GL_FILL as a GL_QUAD_STRIP per row; Mesa (vbo_exec_EvalMesh2) draws a
        GL_TRIANGLE_STRIP of the same vertices, which splits each cell along the other
        diagonal (and provokes flat shading per triangle): the strip Mesa draws is used, the
        frame GL drew being what the import must match. The grid is evaluated at once."""
        mode, i1, i2, j1, j2 = (int(v) if not isinstance(v, str) else v for v in call.args.values())
        self.lt.pending = set()
        if not self.recording:
            return
        if mode != "GL_FILL":
            self.left.add("lines" if mode == "GL_LINE" else "points", call.no)
            return
        if j2 <= j1 or i2 < i1:
            return
        i, j = np.meshgrid(np.arange(i1, i2 + 1), np.arange(j1, j2 + 1))  # (rows of v, columns of u)
        un, u1, u2, vn, v1, v2 = self.grid2
        coords = np.stack([i * (u2 - u1) / un + u1, j * (v2 - v1) / vn + v1], axis=-1).reshape(-1, 2)
        got = self.eval_points(coords)
        if got is None:
            return
        pos, normals, colors = got
        cols = i2 - i1 + 1
        strip_index = np.arange(cols)
        for row in range(j2 - j1):
            lo, hi = row * cols + strip_index, (row + 1) * cols + strip_index
            order = np.stack([lo, hi], axis=1).reshape(-1)  # (u_i, v_j), (u_i, v_j+1), ...
            col = colors[order] if colors is not None else np.tile(self.lt.color, (len(order), 1))
            if colors is not None and "GL_COLOR_MATERIAL" in self.enabled:
                saved = (self.lt.color, self.lt.material, self.lt.material_version, self.cm_fresh)
                mats = []
                for c in col:
                    self.set_color(tuple(c))
                    mats.append(self.lt.material)
                self.lt.color, self.lt.material, self.lt.material_version, self.cm_fresh = saved
            else:
                mats = [self.lt.material] * len(order)
            self.draw(call.no, "GL_TRIANGLE_STRIP", pos[order], normals[order], col, mats,
                      own_colors=colors is not None)

    def _glEvalMesh1(self, call):
        if self.recording:
            mode = call.arg(0)
            self.left.add("points" if mode == "GL_POINT" else "lines", call.no)

