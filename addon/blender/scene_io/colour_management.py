"""Colour management that shows GL's values as GL showed them.

GL writes its clamped colours straight into the framebuffer: they are display values, sent to
the monitor unchanged. Blender treats what a shader returns as scene-linear and sends it through
the scene's view transform on the way to the screen and to 8-bit files. Only the Raw view
transform (OCIO colour space Non-Color, for every display device of Blender 4.5 and 5.0) passes
the values through unchanged; Standard applies the sRGB encoding (GL 0.5 becomes 188/255, not
128), AgX and Filmic tone-map. Exposure, gamma, curves, white balance and a look all act after
that, and dithering adds noise of up to one 8-bit step. Measured (tests/blender/
test_colour_management.py): with PASSTHROUGH an 8-bit PNG holds round(255·v) for every value.

The display device does not change Raw's numbers, but Blender 5.0 tags the PNGs it writes with
the display's cICP and ICC profile (Display P3: primaries 12, transfer 13): a colour-managed
viewer then converts GL's values from P3 to the monitor, which GL never did. 4.5 writes no tag.
So the display device must be sRGB, the space a GL framebuffer was shown in.

The viewport's Material Preview and Rendered modes use the same scene settings (the view
transform, look, exposure, gamma, curves and display), so one setting serves both.
"""
from __future__ import annotations

# (path from the scene, value, label): applied in this order, because changing the display
# device can reset the view transform, and the view transform can reset the look
PASSTHROUGH = (
    ("display_settings.display_device", "sRGB", "Display Device"),
    ("view_settings.view_transform", "Raw", "View Transform"),
    ("view_settings.look", "None", "Look"),
    ("view_settings.exposure", 0.0, "Exposure"),
    ("view_settings.gamma", 1.0, "Gamma"),
    ("view_settings.use_curve_mapping", False, "Curves"),
    ("view_settings.use_white_balance", False, "White Balance"),  # Blender 4.3+
)
# not a viewing choice, so set even when the user keeps theirs: the factory dither (1.0) adds up
# to one 8-bit step of noise; an output override writes files with its own view and, for EXR,
# its own linear colour space, whatever the scene shows
DITHER = ("render.dither_intensity", 0.0, "Dither")
OUTPUT = ("render.image_settings.color_management", "FOLLOW_SCENE", "Output Color Management")
# the override's own settings: turning the override on again copies the scene's current ones
# into them (measured, 5.0), so they are watched (KEEP: never set, kept if anything changes
# them) and Restore puts them back after it (settings_backup.restore)
KEEP = None
OVERRIDE_SETTINGS = tuple((f"render.image_settings.{path}", KEEP, f"Output {label}")
                          for path, _, label in PASSTHROUGH) + (
    ("render.image_settings.linear_colorspace_settings.name", KEEP, "Output Linear Color Space"),)
ALWAYS = (DITHER, OUTPUT) + OVERRIDE_SETTINGS


def resolve(scene, path: str):
    """(owner, attribute) of a dotted path from the scene, or None when this Blender lacks it."""
    owner_path, _, attr = path.rpartition(".")
    try:
        owner = scene.path_resolve(owner_path) if owner_path else scene
    except ValueError:
        return None
    if owner is None or attr not in owner.bl_rna.properties:
        return None
    return owner, attr


def get(scene, path: str):
    found = resolve(scene, path)
    return None if found is None else getattr(*found)


def differs(current, wanted) -> bool:
    if isinstance(wanted, float):
        return current is None or abs(float(current) - wanted) > 1e-9
    return current != wanted


def issues(scene) -> list[tuple[str, str]]:
    """Why the scene's colour management would change GL's look: (setting, why) pairs, empty
    when it shows GL's values. Settings this Blender lacks are skipped."""
    out = []
    for path, wanted, label in PASSTHROUGH + ALWAYS:
        if wanted is KEEP:  # not read at all: reading some unset settings makes Blender log a warning
            continue
        current = get(scene, path)
        if current is None or not differs(current, wanted):
            continue
        if path.endswith("view_transform"):
            why = "sRGB-encodes GL's values (0.5 shows as 188/255)" if current == "Standard" else \
                "tone-maps GL's values"
            out.append((f"View Transform {current}", f"{why}; Raw shows them as GL did"))
        elif path.endswith("display_device"):
            out.append((f"Display Device {current}", f"files are tagged {current}, viewers convert GL's values; "
                                                     "use sRGB"))
        elif path.endswith("color_management"):
            out.append(("Output Color Management Override", "saved images use other settings than the view"))
        elif isinstance(wanted, str):
            out.append((f"{label} {current}", f"changes GL's colors (GL: {wanted})"))
        elif isinstance(wanted, bool):
            out.append((f"{label} On", "changes GL's colors"))
        else:
            out.append((f"{label} {current:g}", f"changes GL's colors (GL: {wanted:g})"))
    return out


def scene_linear_to_display(c: float) -> float:
    """One channel of a scene-linear colour (what Blender's COLOR swatches, a Principled BSDF's
    Base Color among them, hold) as the display value its swatch shows: the sRGB transfer
    function, IEC 61966-2-1:1999 §5.2 (12.92·c below 0.0031308, else 1.055·c^(1/2.4) − 0.055).
    That display value is what a GL colour is (a COLOR_GAMMA swatch shows it unconverted), so
    the colour the artist saw carries over to GL unchanged."""
    if c <= 0.0031308:
        return 12.92 * c
    return 1.055 * c ** (1.0 / 2.4) - 0.055
