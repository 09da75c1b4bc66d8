"""Nodes and compile time of per-object draw state lit per pixel: N objects (1, 10, 100) of one
material sharing K states (1: the scene's; 3: the scene's, lighting off, two-sided +
GL_NORMALIZE + back faces culled), imported from a scene file with method 'pixel'.

    PYTHONPATH=... python tests/bench/bench_pixel_states.py [--counts 1 10 100] [--runs 3]

Prints a table (docs/benchmarks.md, "Per-object draw state per pixel"): the add-on's shared
groups (lighting groups and the rig) and their nodes, the material's own nodes (one group node
per distinct state and the selection by gl_pixel_state), and compile_scene's time after an
import with compile=False, median (min-max) of the runs, each in a fresh file. Asserts nothing
about time.
"""
from __future__ import annotations

import argparse
import copy
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "tests" / "blender")]

STATES = [None, {"lighting": False},
          {"light_model": {"two_side": True}, "normal_mode": "normalize", "cull_face": "back"}]


def scene(n: int, k: int) -> dict:
    from blender_helpers import QUAD, scene_dict

    d = scene_dict(version=2)
    d["objects"] = [{"name": f"o{i}", "mesh": copy.deepcopy(QUAD), "material": "m", "state": STATES[i % k],
                     "transform": [{"translate": [(i % 10) * 0.2 - 1.0, (i // 10) * 0.2 - 1.0, 0.0]},
                                   {"scale": [0.08, 0.08, 0.08]}]} for i in range(n)]
    return d


def measure(n: int, k: int) -> dict:
    import bpy

    from gl_lighting.blender import stored_state
    from gl_lighting.blender.nodegen import compiler
    from gl_lighting.blender.scene_io import importer
    from gl_lighting.core import scene as sc

    bpy.ops.wm.read_homefile(use_empty=True)
    importer.build_scene(sc.scene_from_dict(scene(n, k)), method="pixel", compile=False)
    seconds = compiler.compile_scene(bpy.context.scene, method="pixel").seconds

    def count(tree):
        return len([x for x in tree.nodes if x.bl_idname != "NodeFrame"])

    shared = [g for g in bpy.data.node_groups if stored_state.is_own(g, "lighting") or stored_state.is_own(g, "rig")]
    return {"objects": n, "states": k, "groups": len(shared), "group nodes": sum(count(g) for g in shared),
            "material nodes": count(bpy.data.materials["m"].node_tree), "compile s": seconds}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--counts", type=int, nargs="+", default=[1, 10, 100])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    rows = []
    for k in (1, 3):
        for n in args.counts:
            runs = [measure(n, k) for _ in range(args.runs)]
            row = dict(runs[0])
            t = [r["compile s"] for r in runs]
            row["compile s"] = f"{statistics.median(t):.3f} ({min(t):.3f}–{max(t):.3f})"
            rows.append(row)
    keys = list(rows[0])
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(str(r[c]) for c in keys) + " |")


if __name__ == "__main__":
    main()
