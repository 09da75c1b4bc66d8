"""Wavefront .mtl material libraries (the usual material format of legacy GL model viewers) read
into GL materials.

What maps onto glMaterial (both faces, as viewers passed GL_FRONT_AND_BACK):

| .mtl | glMaterial |
|---|---|
| `Ka r g b` | GL_AMBIENT (alpha 1) |
| `Kd r g b` | GL_DIFFUSE; its alpha is `d` (GL's lit alpha is the diffuse alpha) |
| `Ks r g b` | GL_SPECULAR (alpha 1) |
| `Ke r g b` | GL_EMISSION (alpha 1) |
| `Ns e` | GL_SHININESS, by the Ns mapping below |
| `d a`, `Tr t` | the diffuse alpha: a, or 1 - t |
| `illum 1` | no highlight: GL_SPECULAR is (0, 0, 0, 1) |
| `illum 2` | as given |

A component given as one number is all three (`Ka 0.3` = `Ka 0.3 0.3 0.3`, as the format says).
What a material does not say is GL's initial material (ambient 0.2, diffuse 0.8, specular 0,
emission 0, shininess 0), as Nate Robins' GLM loader did.

Ns runs over [0, 1000] in the format and GL_SHININESS over [0, 128]. NS_MAPPINGS:
- "glm" (default): shininess = Ns / 1000 · 128, as GLM (glm.c, the loader of the GLUT-era
  examples) wrote it, so the whole .mtl range fits GL's;
- "direct": shininess = min(Ns, 128), as viewers that passed Ns straight to glMaterialf did.

Everything else (texture maps, `Ni`, `Tf`, spectral and CIE XYZ colours, reflection models
`illum` 0 and 3-10, `sharpness`, ...) is reported with its line, never applied silently.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from . import state as st
from .state import GLStateError

NS_MAPPINGS = ("glm", "direct")
NS_MAX = 1000.0
MAX_BYTES = 16 * 1024 * 1024


@dataclass
class Unsupported:
    line: int
    statement: str
    reason: str

    def __str__(self) -> str:
        return f"line {self.line}: {self.statement}: {self.reason}"


@dataclass
class MtlLibrary:
    materials: dict = field(default_factory=dict)  # name -> state.MaterialPair (front = back)
    unsupported: list = field(default_factory=list)  # Unsupported, in file order
    ns_mapping: str = "glm"


def shininess_of(ns: float, mapping: str = "glm") -> float:
    if mapping == "glm":
        return min(max(ns, 0.0), NS_MAX) / NS_MAX * 128.0
    return min(max(ns, 0.0), 128.0)


def _numbers(where: str, args: list[str], n: int) -> list[float]:
    try:
        values = [float(a) for a in args]
    except ValueError:
        raise GLStateError(where, " ".join(args), "must be numbers") from None
    if not all(math.isfinite(v) for v in values):
        raise GLStateError(where, " ".join(args), "must be finite numbers")
    allowed = (1, 3) if n == 3 else (n,)
    if len(values) not in allowed:
        raise GLStateError(where, " ".join(args), "must be 1 or 3 numbers" if n == 3 else "must be one number")
    return values * 3 if len(values) < n else values


_COLOUR = {"Ka": "ambient", "Kd": "diffuse", "Ks": "specular", "Ke": "emission"}
_IGNORED_WORDS = {"Ni": "optical density (refraction) has no glMaterial equivalent",
                  "Tf": "transmission filter has no glMaterial equivalent",
                  "sharpness": "reflection sharpness has no glMaterial equivalent"}


def parse(text: str, source: str = "mtl", ns_mapping: str = "glm") -> MtlLibrary:
    st.check_choice("ns_mapping", ns_mapping, NS_MAPPINGS)
    lib = MtlLibrary(ns_mapping=ns_mapping)
    current, values, first_line = None, {}, {}

    def finish():
        if current is None:
            return
        m = replace(st.Material(), **{k: v for k, v in values.items() if k != "_alpha" and k != "_illum"})
        alpha = values.get("_alpha")
        if alpha is not None:
            m = replace(m, diffuse=(*m.diffuse[:3], alpha))
        if values.get("_illum") == 1:
            m = replace(m, specular=(0.0, 0.0, 0.0, 1.0))
        lib.materials[current] = st.MaterialPair(m, m)

    for number, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        word, *args = line.split()
        where = f"{source}:{number} {word}"
        if word == "newmtl":
            finish()
            name = " ".join(args)
            if not name:
                raise GLStateError(where, "", "needs a material name")
            if name in first_line:
                raise GLStateError(where, name, f"repeats the material of line {first_line[name]}")
            current, values, first_line[name] = name, {}, number
            continue
        if current is None:
            raise GLStateError(where, line, "comes before the first newmtl")
        if word in _COLOUR:
            if args and args[0] in ("spectral", "xyz"):
                lib.unsupported.append(Unsupported(number, line, f"{args[0]} colours have no RGB glMaterial value"))
                continue
            rgb = _numbers(where, args, 3)
            values[_COLOUR[word]] = (*rgb, 1.0)
        elif word == "Ns":
            (ns,) = _numbers(where, args, 1)
            values["shininess"] = shininess_of(ns, ns_mapping)
        elif word in ("d", "Tr"):
            if args and args[0] == "-halo":
                lib.unsupported.append(Unsupported(number, line, "halo dissolve has no GL equivalent"))
                continue
            (a,) = _numbers(where, args, 1)
            if not 0.0 <= a <= 1.0:
                raise GLStateError(where, a, "must be in [0, 1]")
            values["_alpha"] = a if word == "d" else 1.0 - a
        elif word == "illum":
            (model,) = _numbers(where, args, 1)
            if model in (1.0, 2.0):
                values["_illum"] = int(model)
            else:
                lib.unsupported.append(Unsupported(number, line, "only illum 1 (no highlight) and 2 (highlight) are GL "
                                                                  "lighting; read as 2"))
        elif word.startswith("map_") or word in ("bump", "disp", "decal", "refl"):
            lib.unsupported.append(Unsupported(number, line, "textures are not part of GL lighting"))
        elif word in _IGNORED_WORDS:
            lib.unsupported.append(Unsupported(number, line, _IGNORED_WORDS[word]))
        else:
            lib.unsupported.append(Unsupported(number, line, "unknown statement"))
    finish()
    return lib


def load(path: str | Path, ns_mapping: str = "glm") -> MtlLibrary:
    path = Path(path)
    if not path.is_file():
        raise GLStateError(str(path), "not a regular file", "must be a .mtl file")
    if path.stat().st_size > MAX_BYTES:
        raise GLStateError(str(path), f"{path.stat().st_size} bytes", f"must be at most {MAX_BYTES} bytes")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        text = path.read_text(encoding="latin-1")  # .mtl files predate UTF-8; names may be Latin-1
    return parse(text, path.name, ns_mapping)
