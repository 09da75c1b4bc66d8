"""GL's matrix stacks (GL 2.1 §2.11.2): MatrixMode, Load/Mult, Push/Pop, Translate, Rotate,
Scale, Frustum, Ortho. GLU's gluPerspective and gluLookAt reach a trace as the glMultMatrix and
glTranslate calls GLU makes, so they need nothing of their own.

Matrices are float64 4x4 with column vectors (M · T, as glMultMatrix does); a matrix argument
in a trace is column-major (§2.11.2: m[0..3] is the first column).
"""
from __future__ import annotations

import numpy as np

from .. import transforms as tf
from . import TraceError

MODES = ("GL_MODELVIEW", "GL_PROJECTION", "GL_TEXTURE", "GL_COLOR")


class MatrixStacks:
    def __init__(self):
        self.stacks = {m: [np.eye(4)] for m in MODES}
        self.mode = "GL_MODELVIEW"

    @property
    def modelview(self) -> np.ndarray:
        return self.stacks["GL_MODELVIEW"][-1]

    @property
    def projection(self) -> np.ndarray:
        return self.stacks["GL_PROJECTION"][-1]

    def _set(self, m: np.ndarray):
        self.stacks[self.mode][-1] = m

    def _mult(self, m: np.ndarray):
        self._set(self.stacks[self.mode][-1] @ m)

    def call(self, call) -> bool:
        """Apply a matrix call; False if `call` is not one."""
        name = call.name
        if name == "glMatrixMode":
            mode = call.arg(0)
            if mode not in MODES:
                raise TraceError(f"call {call.no} glMatrixMode({mode}): not a GL 2.1 matrix mode")
            self.mode = mode
        elif name == "glLoadIdentity":
            self._set(np.eye(4))
        elif name in ("glLoadMatrixf", "glLoadMatrixd", "glMultMatrixf", "glMultMatrixd",
                      "glLoadTransposeMatrixf", "glLoadTransposeMatrixd", "glMultTransposeMatrixf",
                      "glMultTransposeMatrixd"):
            values = call.arg(0)
            if not isinstance(values, list) or len(values) != 16:
                raise TraceError(f"call {call.no} {name}: expected 16 values, got {values!r}")
            m = np.array(values, dtype=float).reshape(4, 4)
            m = m if "Transpose" in name else m.T
            self._set(m) if name.startswith("glLoad") else self._mult(m)
        elif name in ("glTranslatef", "glTranslated"):
            self._mult(tf.translate(*call.args.values()))
        elif name in ("glScalef", "glScaled"):
            self._mult(tf.scale(*call.args.values()))
        elif name in ("glRotatef", "glRotated"):
            a, x, y, z = call.args.values()
            if x == y == z == 0:
                return True  # GL leaves the matrix undefined-ish; Mesa leaves it unchanged
            self._mult(tf.rotate(a, x, y, z))
        elif name == "glFrustum":
            self._mult(tf.frustum(*call.args.values()))
        elif name == "glOrtho":
            self._mult(tf.ortho(*call.args.values()))
        elif name == "glPushMatrix":
            stack = self.stacks[self.mode]
            stack.append(stack[-1].copy())
        elif name == "glPopMatrix":
            stack = self.stacks[self.mode]
            if len(stack) == 1:
                raise TraceError(f"call {call.no} glPopMatrix: the {self.mode} stack is empty (GL_STACK_UNDERFLOW)")
            stack.pop()
        else:
            return False
        return True
