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
import statistics

from common import count_nodes, machine_line, print_table, quads_with_states

STATES = [None, {"lighting": False},
          {"light_model": {"two_side": True}, "normal_mode": "normalize", "cull_face": "back"}]


def scene(n: int, k: int) -> dict:
    return quads_with_states(n, STATES, k)


def measure(n: int, k: int) -> dict:
    import bpy

    from gl_lighting.blender import stored_state
    from gl_lighting.blender.nodegen import compiler
    from gl_lighting.blender.scene_io import importer
    from gl_lighting.core import scene as sc

    bpy.ops.wm.read_homefile(use_empty=True)
    importer.build_scene(sc.scene_from_dict(scene(n, k)), method="pixel", compile=False)
    seconds = compiler.compile_scene(bpy.context.scene, method="pixel").seconds

    shared = [g for g in bpy.data.node_groups if stored_state.is_own(g, "lighting") or stored_state.is_own(g, "rig")]
    return {"objects": n, "states": k, "groups": len(shared), "group nodes": sum(count_nodes(g) for g in shared),
            "material nodes": count_nodes(bpy.data.materials["m"].node_tree), "compile s": seconds}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--counts", type=int, nargs="+", default=[1, 10, 100])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    print(machine_line(), flush=True)
    rows = []
    for k in (1, 3):
        for n in args.counts:
            runs = [measure(n, k) for _ in range(args.runs)]
            row = dict(runs[0])
            t = [r["compile s"] for r in runs]
            row["compile s"] = f"{statistics.median(t):.3f} ({min(t):.3f}–{max(t):.3f})"
            rows.append(row)
    print_table(rows)
    print(machine_line("end"))


if __name__ == "__main__":
    main()
