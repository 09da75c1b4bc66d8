"""Every method over every edge case of presets/stability: `make stability` writes
docs/stability.md (a case × method table) and docs/stability.csv from one run.

    .venv/bin/python tests/bench/stability.py [--skip-eevee] [--out docs]

For each case and method: the max error on interior pixels against the method's own reference
(the reference's smooth / flat / per-pixel image; Mesa and the Blender methods against the
reference image of their kind), the count of NaN and Inf values in the image, and whether the
method is within its tolerance (Cycles 0.5/255, EEVEE 1/255, Mesa 1/255 where it follows the
spec). Per-pixel methods are also measured against GL's own image (the scene's shade model):
where lighting per pixel cannot match GL (coarse meshes, highlights between vertices), the
table says by how much. Flat comparisons leave out pixels on triangle edges (tie rule).
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "tests")]

from common import machine_line  # noqa: E402
from gl_lighting.core import compare, render as core_render, scene as sc  # noqa: E402

CASES = sorted((ROOT / "presets" / "stability").glob("*.json"))
METHODS = [("reference", "smooth"), ("reference", "flat"), ("reference", "pixel"), ("mesa", "smooth"),
           ("mesa", "flat"), ("cycles", "smooth"), ("cycles", "flat"), ("cycles", "pixel"), ("eevee", "smooth"),
           ("eevee", "pixel")]
# cases whose answer the spec leaves undefined (a division by zero, a direction of a zero
# vector): the reference follows docs/reference-policies.md, which the Blender methods must
# match; Mesa's own answer is shown but is no failure
UNDEFINED = {
    "08-zero-normal-none": "a zero normal", "09-zero-normal-rescale": "a zero normal",
    "10-zero-normal-normalize": "normalising a zero normal", "11-attenuation-all-zero": "1/0 attenuation",
    "12-vertex-at-light": "VP̂ of a zero VP", "13-attenuation-at-light": "1/0 attenuation at the light",
    "27-zero-half-vector": "ĥ of a zero h", "28-zero-spot-direction": "ŝ of a zero spot direction",
}
TOLERANCE_255 = {"reference": 0.0, "mesa": 1.0, "cycles": 0.5, "eevee": 1.0}


def render_blender(s: sc.Scene, engine: str, method: str) -> np.ndarray:
    import bpy

    from gl_lighting.blender.scene_io import exact_render, importer

    bpy.ops.wm.read_homefile(use_empty=True)
    importer.build_scene(s, method=method)
    return exact_render.render(bpy.context.scene, engine=engine).rgba


# float32 against float64 may see these differently: the sign of n·VP̂ with a specular term (f
# of eq. 2.2), the cone test at the cutoff. Every float32 implementation (Mesa, Cycles, EEVEE)
# may go either way on a vertex there, so per-vertex comparisons leave those triangles out.
TIE_RULES = ("terminator tie", "spot cutoff boundary")


def departed_pixels(s: sc.Scene, interior: np.ndarray, rules) -> tuple[np.ndarray, list[str]]:
    """Pixels of triangles touching a vertex under one of the named rules of tests/mesa_gl.py,
    and the names of the rules that fired on interior pixels."""
    from test_mesa_conformance import _excluded_triangles, _our_triangles

    our_tri, our_front = _our_triangles(s)
    with np.errstate(divide="ignore", invalid="ignore"):  # the rules look at zero vectors too
        ex = _excluded_triangles(s)
    t = our_tri.clip(0)
    departed = np.zeros_like(interior)
    fired = []
    for name in rules:
        hit = ((our_front & ex["front"][name][t]) | (~our_front & ex["back"][name][t])) & (our_tri >= 0)
        if (hit & interior).any():
            fired.append(name)
        departed |= hit
    return departed, fired


def evaluate(path: Path, engine: str, method: str, gl=None, refs=None) -> dict:
    s = sc.load(path)
    refs = refs if refs is not None else {}
    for m in ("smooth", "flat", "pixel", s.shade_model):
        if m not in refs:
            refs[m] = core_render.render(s, m)
    row = {"case": path.stem, "engine": engine, "method": method, "notes": ""}
    if engine == "mesa" and len(s.lights) > 8:
        return dict(row, status="n/a", notes="GL has 8 lights (GL_MAX_LIGHTS); Mesa refuses more")
    if engine == "reference":
        img = refs[method].rgba
    elif engine == "mesa":
        img = gl.render(s, method)
    else:
        img = render_blender(s, engine, method)
    own = refs[method]
    mask = core_render.comparable(own, img[..., 3] > 0, method)
    row["non_finite"] = int((~np.isfinite(img)).sum())
    row["pixels"] = int(mask.sum())
    clean = np.nan_to_num(img, nan=0.0, posinf=1.0, neginf=0.0)
    if engine == "mesa":
        mesa_tri = gl.triangle_ids(s)
        our_tri, _ = __import__("test_mesa_conformance")._our_triangles(s)
        mask &= mesa_tri == our_tri  # a pixel centre on a shared edge may go either way
        import mesa_gl

        departed, fired = departed_pixels(s, mask, mesa_gl.RULE_NAMES)
        raw = compare.compare(clean, own.rgba, mask).max_error_255 if mask.any() else 0.0
        row["raw_error_255"] = raw
        if fired:
            row["notes"] = "Mesa departs from the spec here: " + ", ".join(fired) + f" (raw {raw:.3g}/255)"
        mask &= ~departed
        row["pixels"] = int(mask.sum())
    elif engine in ("cycles", "eevee") and method != "pixel" and s.lighting:
        ties, fired = departed_pixels(s, mask, TIE_RULES)
        if fired:
            raw = compare.compare(clean, own.rgba, mask).max_error_255
            row["raw_error_255"] = raw
            row["notes"] = (f"{int((mask & ties).sum())} pixels of triangles on a float32 tie ({', '.join(fired)}) "
                            f"left out (raw {raw:.3g}/255)")
            mask &= ~ties
            row["pixels"] = int(mask.sum())
    row["max_error_255"] = compare.compare(clean, own.rgba, mask).max_error_255 if mask.any() else 0.0
    if method == "pixel":  # what lighting per pixel costs against GL's own image
        gl_img = refs[s.shade_model]
        m2 = compare.interior_mask((img[..., 3] > 0) & gl_img.coverage)
        row["vs_gl_255"] = compare.compare(clean, gl_img.rgba, m2).max_error_255 if m2.any() else 0.0
    ok = row["non_finite"] == 0 and row["max_error_255"] <= TOLERANCE_255[engine] + (1e-9 if engine == "reference"
                                                                                      else 0.0)
    row["status"] = "ok" if ok else "FAIL"
    if engine == "mesa" and not ok and path.stem in UNDEFINED and row["non_finite"] == 0:
        row["status"] = "undefined"
        row["notes"] = (f"{UNDEFINED[path.stem]} is undefined in GL 2.1; Mesa's answer differs from the reference's "
                        f"policy (docs/reference-policies.md) by {row['max_error_255']:.3g}/255")
    return row


def run(eevee: bool) -> list[dict]:
    import mesa_gl

    gl = mesa_gl.context()
    methods = [m for m in METHODS if eevee or m[0] != "eevee"]
    rows = []
    for path in CASES:
        refs = {}
        for engine, method in methods:
            row = evaluate(path, engine, method, gl, refs)
            rows.append(row)
            err = row.get("max_error_255")
            print(f"{path.stem:34s} {engine:9s} {method:6s} {row['status']:4s} "
                  + (f"max {err:.4g}/255" if err is not None else "") + (f"  {row['notes']}" if row["notes"] else ""),
                  flush=True)
    return rows


def _cell(row: dict) -> str:
    if row["status"] == "n/a":
        return "n/a"
    if row["status"] == "undefined":
        return f"{row['max_error_255']:.2g} (undefined) †"
    text = f"{row['max_error_255']:.2g}"
    if row["non_finite"]:
        text += f" ({row['non_finite']} NaN/Inf)"
    if row["notes"]:
        text += " †"
    return text + (" ✓" if row["status"] == "ok" else " ✗")


def markdown(rows: list[dict]) -> str:
    methods = list(dict.fromkeys((r["engine"], r["method"]) for r in rows))
    cases = list(dict.fromkeys(r["case"] for r in rows))
    by = {(r["case"], r["engine"], r["method"]): r for r in rows}
    descriptions = {p.stem: json.loads(p.read_text()).get("description", "") for p in CASES}
    out = ["# Stability: every method over every edge case", "",
           "Generated by `make stability` (tests/bench/stability.py) from one run; do not edit by hand. "
           "The cases are the scene files of presets/stability (each states the spec's answer; "
           "presets/stability/README.md lists them).", "",
           "Each cell: the max error in 1/255 on interior pixels against the method's own reference image "
           "(the reference's smooth, flat or per-pixel image), ✓ within the method's tolerance "
           f"(Cycles {TOLERANCE_255['cycles']}, EEVEE {TOLERANCE_255['eevee']}, Mesa {TOLERANCE_255['mesa']}) "
           "with no NaN or Inf anywhere in the image, ✗ otherwise. "
           "† Mesa departs from GL 2.1 on some of the case's vertices (named rules, docs/mesa-conformance.md): "
           "those pixels are left out and the raw difference is listed below; for the per-vertex Blender "
           "methods, † marks vertices on a float32 tie (the sign of n·VP̂ under a specular term, the cone "
           "boundary), which any float32 implementation may decide either way. (undefined): the spec leaves "
           "the case undefined; the reference follows docs/reference-policies.md and every Blender method "
           "matches it, while Mesa answers otherwise.", "",
           "| case | " + " | ".join(f"{e} {m}" for e, m in methods) + " |",
           "|---|" + "---|" * len(methods)]
    for c in cases:
        out.append(f"| {c} | " + " | ".join(_cell(by[(c, e, m)]) if (c, e, m) in by else "" for e, m in methods) + " |")
    total = sum(1 for r in rows if r["status"] != "n/a")
    failed = [r for r in rows if r["status"] == "FAIL"]
    nonfinite = sum(r.get("non_finite", 0) for r in rows)
    out += ["", f"{total} runs, {len(failed)} beyond tolerance, {nonfinite} NaN/Inf values in all images.", ""]
    out += ["## Where per-pixel lighting cannot match GL", "",
            "Per-pixel methods match the per-pixel reference (above); against GL's own image (the scene's "
            "shade model, lit per vertex) they differ by:", "",
            "| case | reference pixel | Cycles pixel | EEVEE pixel |", "|---|---|---|---|"]
    for c in cases:
        vals = [by.get((c, e, "pixel"), {}).get("vs_gl_255") for e in ("reference", "cycles", "eevee")]
        out.append(f"| {c} | " + " | ".join("" if v is None else f"{v:.3g}" for v in vals) + " |")
    eevee = [r["max_error_255"] for r in rows if r["engine"] == "eevee" and r["status"] == "ok"]
    cycles = [r["max_error_255"] for r in rows if r["engine"] == "cycles" and r["status"] == "ok"]
    if eevee or cycles:
        out += ["", "## Where a method cannot be exact", ""]
        if cycles:
            out.append(f"- Cycles computes in float32: at most {max(cycles):.2g}/255 over every case and method here "
                       "(the reference is float64).")
        if eevee:
            out.append(f"- EEVEE's film stores half floats and rounds towards zero: up to {max(eevee):.2g}/255 here, "
                       "about one half-float step (2^-11 relative) below 1; within its 1/255 tolerance, never exact.")
        out.append("- Per pixel cannot match GL's per-vertex image on coarse meshes or where a highlight or a spot "
                   "edge falls between vertices: the table above says by how much; it is a labelled deviation.")
    notes = [r for r in rows if r["notes"]]
    if notes:
        out += ["", "## Notes", ""]
        out += [f"- {r['case']}, {r['engine']} {r['method']}: {r['notes']}" for r in notes]
    out += ["", "## The cases", "", "| case | what the spec says |", "|---|---|"]
    out += [f"| {c} | {descriptions.get(c, '')} |" for c in cases]
    return "\n".join(out) + "\n"


FIELDS = ["case", "engine", "method", "status", "max_error_255", "raw_error_255", "vs_gl_255", "non_finite", "pixels",
          "notes"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--skip-eevee", action="store_true")
    p.add_argument("--out", type=Path, default=ROOT / "docs")
    args = p.parse_args(argv)
    rows = run(not args.skip_eevee)
    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "stability.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    (args.out / "stability.md").write_text(markdown(rows))
    failed = [r for r in rows if r["status"] == "FAIL"]
    print(f"wrote {args.out / 'stability.md'}: {len(rows)} runs, {len(failed)} beyond tolerance")
    return 1 if failed else 0


if __name__ == "__main__":
    print(machine_line(), flush=True)
    status = main()
    print(machine_line("end"))
    sys.exit(status)
