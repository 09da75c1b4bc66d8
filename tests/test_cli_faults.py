"""Hostile input and I/O faults (issue 11): each is a clear error (exit 2, one `error:` line with
the path, the value and the rule) or a correct, finite result, never a traceback or a hang."""
import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gl_lighting import cli
from gl_lighting.core import scene as sc
from gl_lighting.core.state import GLStateError

ROOT = Path(__file__).resolve().parents[1]
SPHERE = ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json"


def sphere(**top) -> dict:
    d = json.loads(SPHERE.read_text())
    d["viewport"] = [32, 32]
    d.update(top)
    return d


def write(tmp_path, d, name="scene.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(d))
    return p


def render(capsys, scene_path, out, *extra):
    rc = cli.main(["render", str(scene_path), "--out", str(out), *map(str, extra)])
    cap = capsys.readouterr()
    return rc, cap.out, cap.err


def one_error(rc, err, *needles):
    """exit 2 and a single line `error: ...` holding every needle."""
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("error: "), (rc, err)
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


def run(*args, timeout=60, **kw):
    return subprocess.run([sys.executable, "-m", "gl_lighting", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, **kw)


# --- --out -------------------------------------------------------------------------------------

def test_out_a_directory(tmp_path, capsys):
    (tmp_path / "x.png").mkdir()
    rc, _, err = render(capsys, write(tmp_path, sphere()), tmp_path / "x.png")
    one_error(rc, err, "--out = ", "x.png", "is a directory")


def test_out_unwritable(tmp_path, capsys):
    # /sys refuses new files even to root (chmod would not stop root)
    rc, _, err = render(capsys, write(tmp_path, sphere()), "/sys/gl-lighting-test.png")
    one_error(rc, err, "--out = '/sys/gl-lighting-test.png'", "cannot be written")


def test_out_existing_file_is_replaced_whole(tmp_path, capsys):
    out = tmp_path / "x.npy"
    out.write_bytes(b"old")
    rc, _, err = render(capsys, write(tmp_path, sphere()), out)
    assert rc == 0, err
    assert np.load(out).shape == (32, 32, 4)


def test_file_size_limit_leaves_no_partial_npy(tmp_path):
    # a 256x256 float32 RGBA .npy is 1 MiB; the process may write 64 KiB
    scene = write(tmp_path, sphere(viewport=[256, 256]))
    out = tmp_path / "x.npy"
    out.write_bytes(b"previous")

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (1 << 16, 1 << 16))

    r = run("render", scene, "--out", out, preexec_fn=limit)
    assert r.returncode == 2 and r.stderr.startswith("error: --out = ") and "Traceback" not in r.stderr, r.stderr
    assert out.read_bytes() == b"previous"  # the old file untouched, not a partial new one
    assert [p.name for p in tmp_path.iterdir() if p.name.endswith(".part")] == []


# --- the scene path ----------------------------------------------------------------------------

def test_scene_path_a_directory(tmp_path, capsys):
    rc, _, err = render(capsys, tmp_path, tmp_path / "x.png")
    one_error(rc, err, str(tmp_path), "a directory")


def test_fifo_is_refused_not_waited_on(tmp_path):
    fifo = tmp_path / "scene.json"
    os.mkfifo(fifo)
    r = run("render", fifo, "--out", tmp_path / "x.png", timeout=30)
    assert r.returncode == 2 and "must be a regular file" in r.stderr, r.stderr


def test_dev_zero_is_refused_not_read(capsys, tmp_path):
    rc, _, err = render(capsys, "/dev/zero", tmp_path / "x.png")
    one_error(rc, err, "/dev/zero", "must be a regular file")


def test_scene_file_size_cap(tmp_path, monkeypatch, capsys):
    p = write(tmp_path, sphere(description="x" * 5000))
    monkeypatch.setenv("GL_LIGHTING_MAX_SCENE_BYTES", "4K")
    rc, _, err = render(capsys, p, tmp_path / "x.png")
    one_error(rc, err, f"{p.stat().st_size} bytes", "at most 4096 bytes", "GL_LIGHTING_MAX_SCENE_BYTES")


@pytest.mark.parametrize("encoding, needle", [("utf-16", "UTF-16"), ("latin-1", "byte 0xe9 on line 1")])
def test_not_utf8(tmp_path, capsys, encoding, needle):
    p = tmp_path / "s.json"
    p.write_bytes(json.dumps(sphere(description="Café"), ensure_ascii=False).encode(encoding))
    rc, _, err = render(capsys, p, tmp_path / "x.png")
    one_error(rc, err, str(p), needle, "UTF-8")


def test_utf8_with_a_byte_order_mark_is_read(tmp_path, capsys):
    p = tmp_path / "s.json"
    p.write_bytes(json.dumps(sphere(description="Café"), ensure_ascii=False).encode("utf-8-sig"))
    assert sc.load(p).description == "Café"


@pytest.mark.parametrize("depth", [70, 100_000])
def test_deep_nesting(tmp_path, capsys, depth):
    p = tmp_path / "s.json"
    p.write_text(json.dumps(sphere())[:-1] + ', "view": ' + "[" * depth + "]" * depth + "}")
    rc, _, err = render(capsys, p, tmp_path / "x.png")
    one_error(rc, err, str(p), "nested too deeply", "at most 64")


def test_huge_integers(tmp_path, capsys):
    p = tmp_path / "s.json"
    text = json.dumps(sphere())
    p.write_text(text.replace('"viewport": [32, 32]', '"viewport": [' + "9" * 5000 + ", 32]"))
    rc, _, err = render(capsys, p, tmp_path / "x.png")
    one_error(rc, err, str(p), "not a usable JSON value")
    d = sphere()
    d["lights"][0]["position"] = [10 ** 400, 1, 1, 0]
    rc, _, err = render(capsys, write(tmp_path, d), tmp_path / "x.png")
    one_error(rc, err, "lights[0].position[0] = a whole number of 401 digits: must be within ±3.4e38")
    d = sphere()
    d["objects"][0]["mesh"] = {"sphere": {"radius": 1, "slices": 10 ** 400, "stacks": 8}}
    rc, _, err = render(capsys, write(tmp_path, d), tmp_path / "x.png")
    one_error(rc, err, "objects[0].mesh = ", "needs about", "memory budget")


def test_beyond_gl_light_index(tmp_path, capsys):
    d = sphere(beyond_gl=True)
    d["lights"][0]["index"] = 10 ** 12
    rc, _, err = render(capsys, write(tmp_path, d), tmp_path / "x.png")
    one_error(rc, err, "lights[0].index = 1000000000000: must be at most 255")
    d["lights"][0]["index"] = 255  # the panels' own bound is fine
    rc, _, err = render(capsys, write(tmp_path, d), tmp_path / "x.png")
    assert rc == 0, err


def test_validate_goes_on_after_an_undecodable_file(tmp_path, capsys):
    bad = tmp_path / "latin1.json"
    bad.write_bytes(json.dumps(sphere(description="Café"), ensure_ascii=False).encode("latin-1"))
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    rc = cli.main(["validate", str(bad), str(tmp_path), str(fifo), str(tmp_path / "missing.json"), str(SPHERE)])
    out = capsys.readouterr().out.splitlines()
    assert rc == 1 and len(out) == 5, out
    assert out[0].startswith(f"error  {bad}: ") and "not UTF-8" in out[0]
    assert "a directory" in out[1] and "regular file" in out[2] and "No such file" in out[3]
    assert out[4] == f"ok     {SPHERE}"


# --- non-finite results from finite input --------------------------------------------------------

def test_colours_and_lights_beyond_float_range_are_refused(tmp_path, capsys):
    d = sphere()
    d["materials"]["shiny"]["front"]["diffuse"] = [1e308, -1e308, 1e308, 1]
    rc, _, err = render(capsys, write(tmp_path, d), tmp_path / "x.npy")
    one_error(rc, err, "materials.shiny.front.diffuse[0] = 1e+308: must be within ±3.4e38 (a 32-bit float")
    d = sphere()
    d["lights"][0]["position"] = [1e308, 1, 1, 1]
    rc, _, err = render(capsys, write(tmp_path, d), tmp_path / "x.npy")
    one_error(rc, err, "lights[0].position[0] = 1e+308")


def positional(diffuse, k0=1e-300):
    return {"index": len(diffuse), "diffuse": diffuse, "specular": [0, 0, 0, 1], "ambient": [0, 0, 0, 1],
            "position": [0, 0, 5, 1], "constant_attenuation": k0}


def test_huge_finite_lighting_clamps_as_gl_does(tmp_path, capsys):
    # att = 1/1e-200 times a diffuse of 3e38: 3e238, finite; GL's clamp (§2.14.6) takes it to 1
    d = sphere(lights=[dict(positional([3e38, 0, 0, 1], k0=1e-200), index=0)])
    out = tmp_path / "x.npy"
    rc, _, err = render(capsys, write(tmp_path, d), out)
    assert rc == 0 and err == "", err
    img = np.load(out)
    assert np.isfinite(img).all()
    assert img[16, 16, 0] == 1.0  # the sphere's centre faces the light
    assert img[0, 0].tolist() == [0, 0, 0, 0]


@pytest.mark.parametrize("diffuses", [
    [[3e38, 0, 0, 1]],  # 3e38 / 1e-300 = +inf: a clamp would give 1, but only by luck (see below)
    [[3e38, 0, 0, 1], [-3e38, 0, 0, 1]],  # +inf - inf: the exact sum is 0 (red 0.04), BLAS may say +inf
])
def test_overflowing_lighting_is_refused_naming_the_object(tmp_path, capsys, diffuses):
    d = sphere(lights=[dict(positional(c), index=i) for i, c in enumerate(diffuses)])
    for method in ("smooth", "flat", "pixel"):
        rc, _, err = render(capsys, write(tmp_path, d), tmp_path / "x.npy", "--method", method)
        one_error(rc, err, "objects[0] = 'sphere': its lighting overflows float64")
    assert not (tmp_path / "x.npy").exists()


def test_composed_matrices_overflowing_are_refused(tmp_path, capsys):
    d = sphere(view=[{"scale": [1e38, 1e38, 1e38]}] * 9)
    rc, _, err = render(capsys, write(tmp_path, d), tmp_path / "x.npy")
    line = one_error(rc, err, "view = [{'scale': [1e+38, 1e+38, 1e+38]}", "(9 items)",
                     "overflows float64 at step 8")
    assert "projective" not in line
    d = sphere()
    d["objects"][0]["transform"] = [{"scale": [1e38, 1, 1]}] * 5  # 1e190 each, 1e380 together
    d["view"] = [{"scale": [1e38, 1, 1]}] * 5
    with pytest.raises(GLStateError, match=r"^objects\[0\]\.transform = .*overflows float64"):
        sc.scene_from_dict(d)
    d = sphere(projection={"ortho": [0, 1e-320, -1, 1, -1, 1]})
    with pytest.raises(GLStateError, match=r"^projection\.ortho = .*overflows float64"):
        sc.scene_from_dict(d)


# --- messages ------------------------------------------------------------------------------------

def test_values_are_quoted_as_written_and_short():
    d = sphere()
    d["objects"][0]["mesh"] = {"sphere": {"radius": 1, "slices": 64.0, "stacks": 8}}
    with pytest.raises(GLStateError) as e:
        sc.scene_from_dict(d)
    assert str(e.value) == "objects[0].mesh.sphere.slices = 64.0: must be a whole number >= 3"
    d = sphere()
    d["lights"][0]["spot_cutoff"] = 95  # the existing message, unchanged
    with pytest.raises(GLStateError) as e:
        sc.scene_from_dict(d)
    assert str(e.value) == "lights[0].spot_cutoff = 95: must be in [0, 90] or exactly 180 (GL_INVALID_VALUE)"
    d = sphere()
    d["lights"][0]["position"] = list(range(1_000_000))
    with pytest.raises(GLStateError) as e:
        sc.scene_from_dict(d)
    msg = str(e.value)
    assert len(msg) < 250 and "(1000000 items)" in msg and msg.endswith("must be a list of 4 numbers"), msg
    d = sphere(description="x" * 1_000_000, lighting="y" * 1_000_000)
    with pytest.raises(GLStateError) as e:
        sc.scene_from_dict(d)
    assert len(str(e.value)) < 250 and "(1000000 characters)" in str(e.value)


def test_version_true_is_not_1():
    with pytest.raises(GLStateError, match=r"^version = True: must be 1 or 2$"):
        sc.scene_from_dict(sphere(version=True))
    with pytest.raises(GLStateError, match=r"^version = 1.0: must be 1 or 2$"):
        sc.scene_from_dict(sphere(version=1.0))


def test_atomic_writes_keep_ordinary_permissions(tmp_path, capsys):
    old = os.umask(0o022)
    try:
        out = tmp_path / "x.png"
        rc, _, err = render(capsys, write(tmp_path, sphere()), out)
        assert rc == 0 and (out.stat().st_mode & 0o777) == 0o644  # as open() would make it, not mkstemp's 0600
        out.chmod(0o640)
        render(capsys, write(tmp_path, sphere()), out)
        assert (out.stat().st_mode & 0o777) == 0o640  # a replaced file keeps its own
    finally:
        os.umask(old)
