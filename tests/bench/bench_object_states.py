"""Nodes and compile time of per-object draw state: N objects (1, 10, 100) of one material
sharing K states (1: the scene's; 3: the scene's, GL_FLAT, two-sided + GL_NORMALIZE), lit per
vertex, imported from a scene file.

    PYTHONPATH=... python tests/bench/bench_object_states.py [--counts 1 10 100]

Prints a table (docs/benchmarks.md, "Per-object draw state"): the add-on's shared groups and
their nodes (what grows with distinct states only), the nodes of the objects' own trees (a
few per object, as for any per-vertex object), and the import's compile time. Asserts nothing
about time.
"""
from __future__ import annotations

import argparse

from common import count_nodes, machine_line, print_table, quads_with_states

STATES = [None, {"shade_model": "flat"}, {"light_model": {"two_side": True}, "normal_mode": "normalize"}]


def scene(n: int, k: int) -> dict:
    return quads_with_states(n, STATES, k)


def measure(n: int, k: int) -> dict:
    import bpy

    from gl_lighting.blender import stored_state
    from gl_lighting.blender.nodegen import per_vertex
    from gl_lighting.blender.scene_io import importer
    from gl_lighting.core import scene as sc

    bpy.ops.wm.read_homefile(use_empty=True)
    built = importer.build_scene(sc.scene_from_dict(scene(n, k)))

    shared = [g for g in bpy.data.node_groups if stored_state.is_own(g, "lighting") or stored_state.is_own(g, "rig")]
    own = [per_vertex.our_modifier(o).node_group for o in built.objects]
    return {"objects": n, "states": k, "groups": len(shared), "group nodes": sum(count_nodes(g) for g in shared),
            "object tree nodes": sum(count_nodes(t) for t in own), "per object": sum(count_nodes(t) for t in own) / n,
            "compile s": built.compile.seconds}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--counts", type=int, nargs="+", default=[1, 10, 100])
    args = ap.parse_args()
    print(machine_line(), flush=True)
    rows = [measure(n, k) for k in (1, 3) for n in args.counts]
    print_table(rows)
    print(machine_line("end"))


if __name__ == "__main__":
    main()
