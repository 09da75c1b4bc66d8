"""A seeded fuzz of the loader and the CLI (issue 11). Scene files are mutated (a value replaced by a
hostile one, a key dropped or added, the text cut or corrupted) and rendered or validated. The
invariant: exit 0 with a finite image, or exit 2 with exactly one `error:` line whose path names
a place in the input (a field, the file, an option); never a traceback, never another code.

The generator is plain `random` with a fixed seed, so a failure replays; FUZZ_SEED and FUZZ_CASES
in the environment run other or more cases."""
import contextlib
import io
import json
import os
import random
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gl_lighting import cli
from gl_lighting.core import imageio

ROOT = Path(__file__).resolve().parents[1]
BASES = [ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json", ROOT / "presets" / "scenes" / "redbook-5-3-spotlight.json",
         *sorted((ROOT / "presets" / "stability").glob("2[0-3]-*.json"))]
SEED = int(os.environ.get("FUZZ_SEED", "11"))
CASES = int(os.environ.get("FUZZ_CASES", "600"))

HOSTILE = [None, True, False, "", "x", "\u00e9\u0000", -1, 0, 1, 2, 64.0, 1e-320, -0.0, 3e38, -3e38, 3.5e38, 1e308,
           -1e308, float("nan"), float("inf"), 10 ** 40, 2 ** 63, -(2 ** 63), 10 ** 12, 255, 256, [], {}, [0], [1, 2],
           [0, 0, 0, 0], [0, 0, 1, 0], [1e308] * 4, [3e38, -3e38, 3e38, 1], [[0] * 4] * 4, {"x": 1}, list(range(1000)),
           {"sphere": {"radius": 1, "slices": 10 ** 9, "stacks": 8}}, {"matrix": [[0] * 4] * 4},
           {"plane": {"size": [1, 1], "divisions": [10 ** 5, 10 ** 5]}}, [16384, 16384], [1, 1], [2000, 2000],
           [{"scale": [1e38, 1e38, 1e38]}] * 9, [{"rotate": [30, 1e-320, 0, 0]}], [{"matrix": [[0] * 4] * 4}]]


def places(value, path=()):
    """Every (path, container) in a JSON value, for picking a place to mutate."""
    out = []
    if isinstance(value, dict):
        for k, v in value.items():
            out.append(path + (k,))
            out.extend(places(v, path + (k,)))
    elif isinstance(value, list):
        for i, v in enumerate(value[:6]):
            out.append(path + (i,))
            out.extend(places(v, path + (i,)))
    return out


def set_at(data, path, value):
    node = data
    for k in path[:-1]:
        node = node[k]
    if value is _DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value


_DELETE = object()


def mutate(rng: random.Random, data) -> None:
    for _ in range(rng.randint(1, 3)):
        spots = places(data)
        if not spots:
            return
        path = rng.choice(spots)
        roll = rng.random()
        current = data
        for k in path:
            current = current[k]
        if isinstance(current, (int, float)) and not isinstance(current, bool) and rng.random() < 0.4:
            # a plausible number: exercises the renders rather than the refusals
            set_at(data, path, rng.choice([rng.uniform(-3, 3), rng.randint(0, 9), current * rng.choice([0.5, 2, -1])]))
        elif roll < 0.1:
            set_at(data, path, _DELETE)
        elif roll < 0.15:
            parent = path[:-1]
            node = data
            for k in parent:
                node = node[k]
            if isinstance(node, dict):
                node["unknown_" + str(rng.randint(0, 9))] = 1
        elif roll < 0.2:
            set_at(data, path, f"__DEEP_{rng.choice([10, 70, 3000])}__")  # nested lists, written as text
        else:
            value = rng.choice(HOSTILE)
            set_at(data, path, json.loads(json.dumps(value)) if isinstance(value, (list, dict)) else value)


def scene_text(rng: random.Random) -> bytes:
    data = json.loads(rng.choice(BASES).read_text())
    data["viewport"] = [rng.choice([8, 16, 24]), rng.choice([8, 16, 24])]
    mutate(rng, data)
    text = json.dumps(data)  # NaN and Infinity as Python writes them
    text = re.sub(r'"__DEEP_(\d+)__"', lambda m: "[" * int(m.group(1)) + "]" * int(m.group(1)), text).encode()
    roll = rng.random()
    if roll < 0.05:
        text = text[:rng.randint(0, len(text))]
    elif roll < 0.1:
        i = rng.randrange(len(text))
        text = text[:i] + bytes([rng.randrange(256)]) + text[i + 1:]
    elif roll < 0.12:
        text = text.decode().encode(rng.choice(["utf-16", "utf-32"]))
    return text


def resolves(path: str, data, scene_path: Path) -> bool:
    """The error's path names a place in the input: the file, an option, or fields that exist
    there (the last may be missing: 'is required')."""
    if path.startswith(str(scene_path)) or path.startswith("--") or path.startswith("GL_LIGHTING_"):
        return True
    tokens = re.findall(r"[^.\[\]]+", path)
    node = data
    for n, tok in enumerate(tokens):
        last = n == len(tokens) - 1
        if isinstance(node, dict):
            if tok in node:
                node = node[tok]
                continue
            return last
        if isinstance(node, list):
            if tok.isdigit() and int(tok) < len(node):
                node = node[int(tok)]
                continue
            named = [o for o in node if isinstance(o, dict) and o.get("name") == tok]  # objects[name]
            if named:
                node = named[0]
                continue
            return False
        return last and node is None
    return True


def run_case(args) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = cli.main(args)
        except SystemExit as e:  # argparse's refusals (a value it cannot parse)
            rc = e.code
    return rc, out.getvalue(), err.getvalue()


def check_invariant(rc, out_text, err, scene_path, data, image_path):
    if rc == 0:
        assert err == "", err
        img = np.load(image_path) if image_path.suffix == ".npy" else imageio.read_png(image_path)
        assert img.ndim == 3 and img.shape[2] == 4 and np.isfinite(img).all()
        return "ok"
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("error: "), (rc, err)
    path = lines[0][len("error: "):].split(" = ")[0].split(": ")[0]
    assert resolves(path, data, scene_path), (path, lines[0])
    assert len(lines[0]) < 1200, lines[0]
    return "refused"


def test_fuzz_render_and_validate(tmp_path):
    rng = random.Random(SEED)
    outcomes = {"ok": 0, "refused": 0}
    t0 = time.perf_counter()
    for case in range(CASES):
        text = scene_text(rng)
        p = tmp_path / f"case{case}.json"
        p.write_bytes(text)
        try:
            data = json.loads(text)
        except (ValueError, RecursionError):
            data = None
        method = rng.choice(["smooth", "flat", "pixel", None])
        image = tmp_path / f"case{case}.npy"
        if rng.random() < 0.1:  # hostile places to write
            image = rng.choice([tmp_path, tmp_path / "a-file.txt" / "x.npy", Path("/sys/x.npy"),
                                tmp_path / "new" / "deeper" / f"case{case}.npy", tmp_path / f"case{case}.png"])
            (tmp_path / "a-file.txt").write_text("")
        budget = rng.choice(["64M"] * 8 + ["1", "0", "-5M", "1e3", "lots", "64m", "0.5k"])
        args = ["render", str(p), "--out", str(image), "--memory-budget", budget]
        if method:
            args += ["--method", method]
        try:
            rc, out_text, err = run_case(args)
            outcomes[check_invariant(rc, out_text, err, p, data, image)] += 1
        except BaseException as e:
            raise AssertionError(f"case {case} (FUZZ_SEED={SEED}) of {p}: {type(e).__name__}: {e}\n"
                                 f"{text[:600]!r}") from e
        if image.is_file():
            image.unlink()
    # both outcomes occur: the mutations are neither all harmless nor all fatal
    assert outcomes["ok"] > CASES // 20 and outcomes["refused"] > CASES // 3, outcomes
    # validate of the whole batch: one line per file, every file reported
    rc, out_text, err = run_case(["validate", *map(str, sorted(tmp_path.glob("case*.json"))), "--memory-budget", "64M"])
    lines = out_text.strip().splitlines()
    assert rc in (0, 1) and err == "" and len(lines) == CASES
    assert sum(line.startswith("ok ") for line in lines) >= outcomes["ok"]
    print(f"{CASES} cases in {time.perf_counter() - t0:.1f} s: {outcomes}")


@pytest.mark.parametrize("case", range(6))
def test_fuzz_in_a_subprocess_has_no_traceback(tmp_path, case):
    """The same invariant seen from outside: what a user's shell gets (exit code, stderr)."""
    rng = random.Random(SEED * 1000 + case)
    p = tmp_path / "s.json"
    p.write_bytes(scene_text(rng))
    r = subprocess.run([sys.executable, "-m", "gl_lighting", "render", str(p), "--out", str(tmp_path / "x.npy"),
                        "--memory-budget", "64M"], capture_output=True, text=True, timeout=60)
    assert "Traceback" not in r.stderr and r.returncode in (0, 2), r.stderr
    if r.returncode == 2:
        assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("error: ")
