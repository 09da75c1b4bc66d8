"""The numbers docs/user-guide.md quotes, measured by its figure script (docs/figures/
make_figures.py) from the factory startup file with the add-on's operators, and held to values
from elsewhere: GL's equation by hand, the sRGB encoding by hand (IEC 61966-2-1), and the
project's reference render (gl_lighting.core, checked against Mesa's real GL)."""
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from blender_helpers import require_bpy

bpy = require_bpy()
pytest.importorskip("PIL.Image", reason="the figure script reads Blender's PNGs and writes its figures with Pillow")

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "docs" / "figures"))
import make_figures as figures  # noqa: E402

GUIDE = (ROOT / "docs" / "user-guide.md").read_text(encoding="utf-8")
TOLERANCE = 0.5  # /255, every exact render
AMBIENT_ONLY = 0.2 * 0.2  # GL's initial GL_LIGHT_MODEL_AMBIENT × material GL_AMBIENT (GL_LIGHT0's ambient is black)


@pytest.fixture(autouse=True)
def registered(addon):
    yield addon


def srgb_encode(v):
    v = np.asarray(v, np.float64)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)


def quoted(number) -> bool:
    return re.search(rf"(?<![\d.]){number}/255", GUIDE) is not None


def test_the_factory_cube_is_lit_as_gl():
    f = figures.factory_cube(96)
    rgba = f.images["GL_LIGHT0 on the factory Cube"]
    assert f.numbers["vs_reference"] <= TOLERANCE
    covered = rgba[..., 3] > 0
    # the face turned away from GL_LIGHT0 shows the ambient term alone
    assert rgba[..., :3][covered].min() == pytest.approx(AMBIENT_ONLY, abs=1e-4)
    assert f.numbers["brightest"] > 0.5  # lit, not ambient only


@pytest.mark.parametrize("name, width, quote", [("sphere", 256, 29), ("floor", 256, 34)])
def test_per_pixel_against_gl_at_the_presets_viewport(name, width, quote):
    """The guide's per-pixel numbers: Blender's per-pixel render against GL's image equals the
    reference's own per-pixel image against its GL_SMOOTH one, which is the number quoted."""
    f = figures.methods(name, width)
    assert f.numbers["vertex_vs_gl"] <= TOLERANCE
    assert abs(f.numbers["pixel_vs_gl"] - f.numbers["reference_pixel_vs_gl"]) <= TOLERANCE
    assert round(f.numbers["reference_pixel_vs_gl"]) == quote and quoted(quote)


def test_saved_pngs_raw_and_standard():
    f = figures.views(64)
    assert f.numbers["raw"] <= 1.0  # round(255·v), rounding either side of .5
    assert f.numbers["darkest_raw"] == round(255 * AMBIENT_ONLY) == 10
    assert f.numbers["darkest_standard"] == round(255 * float(srgb_encode(AMBIENT_ONLY))) == 56
    assert f.numbers["standard"] > 50 and f.numbers["agx"] > 20  # visibly different from GL
    assert round(255 * float(srgb_encode(0.5))) == 188
    for n in (10, 56, 188):
        assert quoted(n), n


def test_teapots_table_renders_as_gl():
    f = figures.teapots(96)
    assert f.numbers["materials"] == 24 and f.numbers["vs_reference"] <= TOLERANCE


def test_make_all_writes_small_figures(tmp_path):
    from PIL import Image

    numbers = figures.make_all(tmp_path, width=160)
    for name in ("factory-cube", "per-vertex-per-pixel", "view-transforms", "teapots"):
        with Image.open(tmp_path / f"{name}.png") as im:
            assert im.width <= 400
        assert f"figures/{name}.png" in GUIDE, name
    assert numbers["teapots"]["vs_reference"] <= TOLERANCE
