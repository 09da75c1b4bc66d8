"""The fuzz of tests/test_fuzz_cli.py through `check` (Blender and the reference, compared): exit 0
or 1 with a strict-JSON report, or exit 2 with one `error:` line naming a place in the input."""
import contextlib
import io
import json
import random

from blender_helpers import require_bpy

bpy = require_bpy()

import test_fuzz_cli as fuzz  # noqa: E402  (tests/ is on sys.path: tests/conftest.py)
from gl_lighting import cli  # noqa: E402

CASES = 40


def test_fuzz_check(tmp_path):
    rng = random.Random(fuzz.SEED + 1)
    codes = {0: 0, 1: 0, 2: 0}
    for case in range(CASES):
        text = fuzz.scene_text(rng)
        p = tmp_path / f"case{case}.json"
        p.write_bytes(text)
        try:
            data = json.loads(text)
        except (ValueError, RecursionError):
            data = None
        out, err = io.StringIO(), io.StringIO()
        args = ["check", str(p), "--method", rng.choice(["smooth", "flat", "pixel"]), "--size", "12x12",
                "--out", str(tmp_path / "o"), "--memory-budget", "64M"]
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = cli.main(args)
        lines = [line for line in err.getvalue().splitlines() if line.strip()]
        assert rc in codes, (case, rc, err.getvalue())
        codes[rc] += 1
        if rc == 2:
            assert len(lines) == 1 and lines[0].startswith("error: "), (case, lines)
            path = lines[0][len("error: "):].split(" = ")[0].split(": ")[0]
            assert fuzz.resolves(path, data, p), (case, lines[0])
        else:
            json.loads((tmp_path / "o" / "report.json").read_text(),
                       parse_constant=lambda c: (_ for _ in ()).throw(AssertionError(f"{c} in report.json")))
            (tmp_path / "o" / "report.json").unlink()
    assert codes[0] > 0 and codes[2] > 0, codes
