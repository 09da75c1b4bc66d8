"""What a scene file cannot hold, counted with the first call of each: nothing is dropped
silently. A draw is counted under every feature that would have changed what it shows."""
from __future__ import annotations

# enables that change a filled triangle's pixels and that a scene cannot express
CAPS = {"GL_FOG": "fog", "GL_BLEND": "blending", "GL_STENCIL_TEST": "stencil", "GL_TEXTURE_1D": "textures",
        "GL_TEXTURE_2D": "textures", "GL_TEXTURE_3D": "textures", "GL_TEXTURE_CUBE_MAP": "textures",
        "GL_TEXTURE_RECTANGLE": "textures", "GL_POLYGON_OFFSET_FILL": "polygon offset",
        "GL_ALPHA_TEST": "alpha test", "GL_COLOR_LOGIC_OP": "logic op", "GL_POLYGON_STIPPLE": "polygon stipple",
        "GL_POLYGON_SMOOTH": "polygon smoothing", "GL_SCISSOR_TEST": "scissor test",
        **{f"GL_CLIP_PLANE{i}": "clip planes" for i in range(6)}}

# the order of the summary: the list first, then the rest alphabetically
ORDER = ("lines", "points", "bitmaps", "glDrawPixels", "textures", "fog", "blending", "stencil", "accumulation",
         "polygon offset", "clip planes")


class LeftOut:
    def __init__(self):
        self.counts: dict[str, int] = {}
        self.first: dict[str, int] = {}

    def add(self, what: str, call_no: int, n: int = 1) -> None:
        self.counts[what] = self.counts.get(what, 0) + n
        self.first.setdefault(what, call_no)

    def draw(self, call_no: int, enabled: set, depth: dict) -> None:
        for cap in enabled & CAPS.keys():
            self.add(CAPS[cap], call_no)
        if "GL_DEPTH_TEST" not in enabled:
            self.add("depth test off", call_no)
        elif depth["func"] != "GL_LESS":
            self.add(f"depth func {depth['func']}", call_no)
        if not depth["mask"]:
            self.add("depth writes off", call_no)
        if depth["color_mask"] != (True, True, True, True):
            self.add("colour mask", call_no)

    def keys(self) -> list[str]:
        known = [k for k in ORDER if k in self.counts]
        return known + sorted(k for k in self.counts if k not in ORDER)

    def summary(self) -> str:
        if not self.counts:
            return "left out: nothing"
        return "left out: " + ", ".join(f"{k} x{self.counts[k]} (first call {self.first[k]})" for k in self.keys())

    def as_dict(self) -> dict:
        return {k: {"count": self.counts[k], "first_call": self.first[k]} for k in self.keys()}
