"""Cycles against the reference under projections that are no glFrustum/glOrtho call: GL's initial
identity projection (piglit and ANGLE draw their lighting tests under it), glLoadMatrix of a
frustum, a frustum looking from elsewhere than the eye, a mirrored projection (window winding
flipped: front faces), an orthographic box with its near plane behind the eye, seeded random
projective matrices; and the refusals, with their reasons (space_mapping.projection_camera).

Tolerance: 0.5/255 on interior pixels (measured ~1e-3/255: float32)."""
import numpy as np
import pytest

from blender_helpers import build_and_render, lit_fraction, require_bpy, scene_dict

bpy = require_bpy()

from gl_lighting.core import render, scene as sc, transforms as T  # noqa: E402
from gl_lighting.blender.scene_io import importer  # noqa: E402
from gl_lighting.blender.scene_io.space_mapping import UnsupportedError  # noqa: E402

TOL = 0.5  # /255

# piglit's lighting tests: identity modelview and projection, a sphere of radius 0.8 at the
# origin. Under the identity the near plane (z_ndc = -1) is z_eye = -1, in front of the eye, and
# the far plane z_eye = +1 behind it: GL_LESS keeps the smallest z, the hemisphere facing away
# from the viewer's +Z, whose triangles are clockwise in the window (back faces).
PIGLIT_LIGHTS = [
    {"index": 0, "position": [0.3, 0.6, -1.0, 0.0], "diffuse": [0.6, 0.5, 0.4, 1.0],
     "specular": [0.5, 0.5, 0.5, 1.0]},
    {"index": 1, "position": [-1.0, -0.5, -2.0, 1.0], "diffuse": [0.3, 0.2, 0.4, 1.0],
     "specular": [0.3, 0.3, 0.4, 1.0], "linear_attenuation": 0.2},
]
PIGLIT = dict(projection={"matrix": np.eye(4).tolist()}, view=[], lights=PIGLIT_LIGHTS,
              objects=[{"name": "sphere", "mesh": {"sphere": {"radius": 0.8, "slices": 24, "stacks": 16}},
                        "material": "m"}], viewport=[64, 64])

PLANE = [{"name": "plane", "mesh": {"plane": {"size": [3.0, 3.0], "divisions": [4, 4]}}, "material": "m",
          "transform": [{"rotate": [110.0, 1.0, 0.3, 0.0]}]}]
FRUSTUM = T.frustum(-0.3, 0.5, -0.2, 0.4, 1.0, 20.0)
MIRROR_X = np.diag([-1.0, 1.0, 1.0, 1.0])
# a cabinet projection: x_ndc = (x + z/2)/3, parallel lines of sight along (−1/2, 0, 1), near and
# far planes z = const, oblique to them; around the ball (eye z ≈ −5.5) GL clips nothing
CABINET = np.array([[1.0, 0.0, 0.5, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, -0.1, 0.0], [0.0, 0.0, 0.0, 3.0]]) / 3


def matrix(m):
    return {"matrix": np.asarray(m, dtype=float).tolist()}


def random_projection(seed):
    """A projective matrix the reference accepts and a camera can be: a glFrustum or glOrtho
    times a small rigid motion, sometimes mirrored, times a positive factor."""
    rng = np.random.default_rng(seed)
    l, b = rng.uniform(-0.6, -0.2, 2)
    r, t = rng.uniform(0.2, 0.6, 2)
    if seed % 3 == 2:
        base = T.ortho(4 * l, 4 * r, 4 * b, 4 * t, rng.uniform(-6, 0.5), rng.uniform(8, 12))
    else:
        base = T.frustum(l, r, b, t, rng.uniform(0.5, 1.5), rng.uniform(15, 25))
    axis = rng.normal(size=3)
    motion = T.rotate(rng.uniform(-8, 8), *axis) @ T.translate(*rng.uniform(-0.3, 0.3, 3))
    mirror = np.diag([-1.0 if seed % 2 else 1.0, 1.0, 1.0, 1.0])
    return rng.uniform(0.5, 3.0) * (mirror @ base @ motion)


CASES = {
    "identity-piglit": PIGLIT,
    "identity-piglit-local-viewer": dict(PIGLIT, light_model={"local_viewer": True, "ambient": [0.1, 0.1, 0.1, 1]}),
    "identity-piglit-two-sided": dict(PIGLIT, light_model={"two_side": True, "ambient": [0.1, 0.1, 0.1, 1]}),
    "frustum-as-matrix": dict(projection=matrix(FRUSTUM), viewport=[96, 72]),
    "frustum-from-elsewhere": dict(projection=matrix(FRUSTUM @ T.rotate(12.0, 0.3, 1.0, 0.2)
                                                    @ T.translate(0.4, -0.2, 0.5)),
                                   light_model={"local_viewer": True}, viewport=[96, 72]),
    "infinite-far": dict(projection=matrix(np.vstack([FRUSTUM[:2], [[0.0, 0.0, -1.0, -2.0]], FRUSTUM[3:]])),
                         viewport=[96, 72]),
    "rolled-frustum": dict(projection=matrix(T.rotate(25.0, 0.0, 0.0, 1.0) @ T.perspective(40.0, 1.0, 1.0, 20.0))),
    "mirrored-x-two-sided": dict(projection=matrix(MIRROR_X @ T.perspective(40.0, 1.0, 1.0, 20.0)),
                                 light_model={"two_side": True, "ambient": [0.1, 0.1, 0.1, 1]}, objects=PLANE),
    "mirrored-x-ball": dict(projection=matrix(MIRROR_X @ T.perspective(40.0, 1.0, 1.0, 20.0)),
                            light_model={"two_side": True, "local_viewer": True}),
    "cabinet-clipping-nothing": dict(projection=matrix(CABINET @ T.translate(0.0, 0.0, 5.48)),
                                     light_model={"local_viewer": True}),
    "mirrored-y-two-sided": dict(projection=matrix(np.diag([1.0, -1.0, 1.0, 1.0]) @ FRUSTUM),
                                 light_model={"two_side": True, "ambient": [0.1, 0.1, 0.1, 1]}, objects=PLANE,
                                 viewport=[96, 72]),
    "mirrored-ortho": dict(projection={"ortho": [2.0, -2.0, -2.0, 2.0, -1.0, 10.0]},
                           light_model={"two_side": True, "ambient": [0.1, 0.1, 0.1, 1]}),
    "ortho-near-behind-rotated": dict(projection=matrix(T.ortho(-2.0, 1.5, -1.2, 2.0, -5.0, 10.0)
                                                        @ T.rotate(15.0, 1.0, 1.0, 0.0)),
                                      light_model={"local_viewer": True}, viewport=[96, 80]),
    **{f"random-{seed}": dict(projection=matrix(random_projection(seed)),
                              light_model={"local_viewer": bool(seed % 2), "two_side": seed % 4 == 1,
                                           "ambient": [0.1, 0.1, 0.1, 1]}) for seed in range(6)},
}


@pytest.mark.parametrize("name", list(CASES))
def test_matches_reference(name):
    built, blender, ref, mask, stats = build_and_render(scene_dict(**CASES[name]))
    print(name, stats)
    assert stats.pixels > 300, "too few interior pixels to mean anything"
    assert stats.max_error_255 <= TOL, stats
    assert lit_fraction(ref, mask) > 0.3


@pytest.mark.parametrize("name", ["identity-piglit", "identity-piglit-local-viewer", "frustum-from-elsewhere",
                                  "mirrored-x-two-sided"])
def test_matches_reference_per_vertex(name):
    """The per-vertex trees read the GL eye through drivers (the geometry rig), not Vector Transform."""
    built, blender, ref, mask, stats = build_and_render(scene_dict(**CASES[name]), method="smooth")
    print(name, stats)
    assert stats.pixels > 300
    assert stats.max_error_255 <= TOL, stats


def test_identity_shows_the_far_hemisphere_as_back_faces():
    """Under the identity GL keeps z < 0 (GL_LESS on z_ndc = z_eye): with two-sided lighting the
    visible triangles are lit as back faces, by the back material, with the normal flipped."""
    d = scene_dict(**CASES["identity-piglit-two-sided"])
    built, blender, ref, mask, stats = build_and_render(d)
    cam = built.camera
    assert tuple(cam["gl_eye_axis"]) == pytest.approx((0.0, 0.0, -1.0))  # the camera looks along GL's +Z
    assert stats.max_error_255 <= TOL
    one_sided = render.render(sc.scene_from_dict(scene_dict(**PIGLIT)), "pixel")
    assert np.abs(ref.rgba[..., :3][mask] - one_sided.rgba[..., :3][mask]).max() > 0.05  # back colours differ


def test_mirrored_projection_shows_the_other_face():
    """diag(-1, 1, 1, 1)·P flips the window winding (§2.14.1 eq. 2.6): the side of the plane facing
    the viewer is GL's back face under the mirror and its front face without; Blender's world is
    mirrored for it (Placement.mirrored) and its image matches the reference either way."""
    built, blender, ref, mask, stats = build_and_render(scene_dict(**CASES["mirrored-x-two-sided"]))
    assert built.placement.mirrored and stats.max_error_255 <= TOL
    plain = render.render(sc.scene_from_dict(scene_dict(**dict(CASES["mirrored-x-two-sided"],
                                                               projection={"perspective": [40.0, 1.0, 1.0, 20.0]}))),
                          "pixel")
    both = mask & plain.coverage[:, ::-1]
    assert both.sum() > 300
    front_unlit = [0.05 + 0.2 * (0.1 + 0.05), 0.2 * 0.15, 0.2 * 0.15]  # e + a_cm·(a_cs + LIGHT0's ambient)
    assert np.abs(ref.rgba[..., :3][mask] - front_unlit).max() < 1e-6
    assert np.abs(ref.rgba[..., :3][both] - plain.rgba[:, ::-1, :3][both]).max(axis=1).min() > 0.02


REFUSED = {
    "far-nearer-than-near": (T.frustum(-0.5, 0.5, -0.5, 0.5, 20.0, 1.0), "farthest surface"),
    "singular": (np.diag([1.0, 1.0, 0.0, 1.0]), "is singular"),
    "nothing-visible": (np.diag([1.0, 1.0, 1.0, -1.0]), "draws nothing"),
}


@pytest.mark.parametrize("name", list(REFUSED))
def test_refused_with_the_reason(name):
    m, reason = REFUSED[name]
    s = sc.scene_from_dict(scene_dict(projection=matrix(m)))
    before = {k: len(getattr(bpy.data, k)) for k in ("objects", "cameras", "meshes", "materials")}
    with pytest.raises(UnsupportedError, match=reason) as e:
        importer.build_scene(s)
    assert e.value.path == "projection"
    assert {k: len(getattr(bpy.data, k)) for k in before} == before  # nothing half-written


@pytest.mark.parametrize("name", ["identity-piglit-local-viewer", "identity-piglit-two-sided", "frustum-from-elsewhere",
                                  "mirrored-x-ball"])
def test_export_reads_the_gl_eye_back(name):
    """Export writes the camera's own box seen from the GL eye (gl_eye_position, gl_eye_axis) as a
    matrix projection: the exported scene's reference image is the imported one's."""
    from gl_lighting.blender.scene_io import exporter
    from gl_lighting.core import compare

    d = scene_dict(**CASES[name])
    importer.build_scene(sc.scene_from_dict(d), method="pixel")
    out = exporter.export_scene(bpy.context.scene).scene
    assert "matrix" in out.projection
    a, b = render.render(sc.scene_from_dict(d), "pixel"), render.render(out, "pixel")
    mask = render.comparable(a, b.coverage, "pixel")
    assert mask.sum() > 300 and compare.compare(b.rgba, a.rgba, mask).max_error_255 < 0.05


@pytest.mark.parametrize("name", ["identity-piglit", "identity-piglit-local-viewer", "frustum-from-elsewhere"])
def test_uber_build_reads_the_gl_eye_too(name):
    """The uber rig takes the GL eye from gl_eye_position/gl_eye_axis as the specialised rigs do."""
    from gl_lighting.blender.nodegen import compiler
    from gl_lighting.blender.scene_io import exact_render
    from gl_lighting.core import compare

    s = sc.scene_from_dict(scene_dict(**CASES[name]))
    built = importer.build_scene(s, method="pixel", compile=False)
    compiler.compile_scene(built.scene, method="pixel", build="uber")
    got = exact_render.render(built.scene).rgba
    ref = render.render(s, "pixel")
    mask = render.comparable(ref, got[..., 3] > 0, "pixel")
    assert mask.sum() > 300 and compare.compare(got, ref.rgba, mask).max_error_255 <= TOL


def test_the_checker_runs_an_identity_projection_scene(tmp_path, capsys):
    """`check` on a piglit-style scene file (identity modelview and projection) passes."""
    import json

    from gl_lighting import cli

    path = tmp_path / "piglit.json"
    path.write_text(json.dumps(scene_dict(**PIGLIT)))
    assert cli.main(["check", str(path), "--method", "pixel", "--out", str(tmp_path / "o")]) == 0, \
        capsys.readouterr().err
    report = json.loads((tmp_path / "o" / "report.json").read_text())
    assert report["ok"] and report["overall"]["max_error_255"] <= TOL
    assert report["camera"]["general"] is True


def test_identity_projection_in_eevee():
    """EEVEE (visual parity, 1/255: half floats) draws the identity projection too."""
    from gl_lighting.blender.scene_io import exact_render

    ok, detail = exact_render.egl_status()
    if not ok:
        pytest.skip(detail)
    built, blender, ref, mask, stats = build_and_render(scene_dict(**CASES["identity-piglit-two-sided"]),
                                                        engine="eevee")
    assert stats.pixels > 300 and stats.max_error_255 <= 1.0, stats


def test_a_damaged_gl_eye_is_named():
    """A camera's gl_eye_axis edited to zero is reported with its path, as every
    stored GL value is; the status line says so."""
    from gl_lighting.blender import stored_state
    from gl_lighting.blender.editing.panels import status
    from gl_lighting.core.state import GLStateError

    built = importer.build_scene(sc.scene_from_dict(scene_dict(**PIGLIT)), method="pixel")
    cam = built.camera
    cam["gl_eye_axis"] = (0.0, 0.0, 0.0)
    with pytest.raises(GLStateError, match="gl_eye_axis.*must not be zero"):
        stored_state.read_eye_frame(cam)
    assert "gl_eye_axis" in status.scene_error(built.scene)


@pytest.mark.parametrize("name", ["identity-piglit-two-sided", "mirrored-x-ball"])
def test_check_a_saved_blend_of_a_general_projection(tmp_path, capsys, name):
    """`check FILE.blend`: the GL state read back (a matrix projection from the camera's GL eye)
    and the .blend as saved both match the reference."""
    import json

    from gl_lighting import cli

    importer.build_scene(sc.scene_from_dict(scene_dict(**CASES[name])), method="pixel")
    blend = tmp_path / "general.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    capsys.readouterr()
    assert cli.main(["check", str(blend), "--method", "pixel", "--out", str(tmp_path / "o")]) == 0, \
        capsys.readouterr().err
    report = json.loads((tmp_path / "o" / "report.json").read_text())
    assert report["ok"] and report["overall"]["max_error_255"] <= TOL and report["overall"]["pixels"] > 300
    assert report["blend_file"]["ok"] and report["blend_file"]["max_error_255"] <= TOL
    assert "matrix" in sc.load(tmp_path / "o" / "scene.json").projection
