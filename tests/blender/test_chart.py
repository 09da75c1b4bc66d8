"""`make chart` runs (tests/bench/chart.py --quick: one scene, one tessellation, one size): every
method produces a row, no image has NaN or Inf, the exact methods are exact against real GL's
image and the per-pixel ones are not (the reason per-pixel is labelled a deviation)."""
import csv
import subprocess
import sys
from pathlib import Path

from blender_helpers import require_bpy

require_bpy()

ROOT = Path(__file__).resolve().parents[2]


def test_quick_chart(tmp_path):
    p = subprocess.run([sys.executable, str(ROOT / "tests" / "bench" / "chart.py"), "--quick", "--skip-eevee",
                        "--out", str(tmp_path)], capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    rows = list(csv.DictReader(open(tmp_path / "chart-speed-accuracy.csv")))
    got = {(r["engine"], r["method"]): r for r in rows}
    assert set(got) == {("reference", "smooth"), ("reference", "flat"), ("reference", "pixel"), ("mesa", "smooth"),
                        ("mesa", "flat"), ("cycles", "smooth"), ("cycles", "flat"), ("cycles", "pixel"),
                        ("cycles", "baseline")}
    assert all(int(r["non_finite"]) == 0 and int(r["pixels"]) > 100 for r in rows)
    err = {k: float(r["max_error_255"]) for k, r in got.items()}
    assert err[("mesa", "smooth")] < 0.05 and err[("cycles", "smooth")] < 0.5 and err[("cycles", "flat")] < 0.5
    assert err[("cycles", "pixel")] > 2.0 and err[("cycles", "baseline")] > 2.0
    for name in ("chart-speed-accuracy.png", "chart-nodes.png", "chart-pixel-nodes.png"):
        assert (tmp_path / name).stat().st_size > 1000
    nodes = list(csv.DictReader(open(tmp_path / "chart-nodes.csv")))
    assert [int(r["lights"]) for r in nodes] == list(range(1, 9))
    assert all(int(r["specialised_nodes"]) < int(r["uber_nodes"]) for r in nodes)
    pixel = list(csv.DictReader(open(tmp_path / "chart-pixel-nodes.csv")))
    assert sorted({(int(r["lights"]), r["method"]) for r in pixel}) == [
        (k, m) for k in (1, 8) for m in ("pixel", "plain", "smooth")]
    # the per-pixel group grows with the lights; per vertex the per-pixel part is the same 2 nodes
    nodes = {(int(r["lights"]), r["method"]): int(r["nodes"]) for r in pixel}
    assert nodes[(8, "pixel")] > nodes[(1, "pixel")] and nodes[(1, "smooth")] == nodes[(8, "smooth")]
    # per shading point, 1 directional light: test_structure.PER_POINT's 18 (the group's 27 nodes
    # but its I/O, 5 products and the 2-node bound), none in the rig (its eye is by drivers)
    per_point = {(int(r["lights"]), r["method"]): int(r["per_point"]) for r in pixel}
    assert per_point[(1, "pixel")] == 18 and per_point[(8, "pixel")] < nodes[(8, "pixel")]
