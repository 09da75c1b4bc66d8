"""Nodes and compile time of lights re-specified between draws (placements): N objects (1, 10,
100) of one material sharing K states (1: every object sees GL_LIGHT0 re-specified under another
modelview; 3: GL_LIGHT0 turned one way, GL_LIGHT0 turned the other, GL_LIGHT1 in another colour),
beside the same objects with no state of their own (the one-state path), lit per vertex,
imported from a scene file.

    PYTHONPATH=... python tests/bench/bench_per_draw_nodes.py [--counts 1 10 100] [--runs 3] [--out docs]

Writes OUT/chart-per-draw-nodes.{csv,png} and prints a table (docs/benchmarks.md, "Per-draw
state"): the add-on's shared node groups (the rig, geometry and shade groups) and their nodes,
which grow with the distinct keys and placements only, the nodes of the objects' own trees, and
the compile time (median, min and max over runs, each in a fresh file). Asserts nothing.
"""
from __future__ import annotations

import argparse
import csv
import statistics
import time
from pathlib import Path

from common import ROOT, count_nodes, machine_line, print_table, quads_with_states

STATES = {
    "none": [None],
    "1": [{"lights": {"0": {"transform": [{"rotate": [60.0, 0.0, 1.0, 0.0]}]}}}],
    "3": [{"lights": {"0": {"transform": [{"rotate": [60.0, 0.0, 1.0, 0.0]}]}}},
          {"lights": {"0": {"transform": [{"rotate": [-50.0, 1.0, 0.0, 0.0]}]}}},
          {"lights": {"1": {"diffuse": [0.1, 0.9, 0.1, 1.0]}}}],
}


def scene(n: int, states: str) -> dict:
    return quads_with_states(n, STATES[states], len(STATES[states]))


def measure(n: int, states: str, runs: int) -> dict:
    import bpy

    from gl_lighting.blender import stored_state
    from gl_lighting.blender.nodegen import compiler, per_vertex
    from gl_lighting.blender.scene_io import importer
    from gl_lighting.core import scene as sc

    times = []
    for _ in range(runs):
        bpy.ops.wm.read_homefile(use_empty=True)
        built = importer.build_scene(sc.scene_from_dict(scene(n, states)), compile=False)
        t0 = time.perf_counter()
        compiler.compile_scene(built.scene)
        times.append(time.perf_counter() - t0)
    shared = [g for g in bpy.data.node_groups if stored_state.is_own(g, "lighting") or stored_state.is_own(g, "rig")]
    own = [per_vertex.our_modifier(o).node_group for o in built.objects]
    return {"objects": n, "states": states, "placements": len(built.placements), "groups": len(shared),
            "group nodes": sum(count_nodes(g) for g in shared), "object tree nodes": sum(count_nodes(t) for t in own),
            "compile s median": statistics.median(times), "compile s min": min(times), "compile s max": max(times)}


def chart(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for states, style in (("none", "k:o"), ("1", "C0-o"), ("3", "C1-s")):
        rs = [r for r in rows if r["states"] == states]
        label = "no state of their own" if states == "none" else f"{states} state(s), light re-specified"
        n = [r["objects"] for r in rs]
        a.plot(n, [r["group nodes"] for r in rs], style, label=f"{label}: shared groups")
        a.plot(n, [r["object tree nodes"] for r in rs], style.replace("-", "--"), alpha=0.6,
               label=f"{label}: objects' own trees")
        b.errorbar(n, [r["compile s median"] for r in rs],
                   yerr=[[r["compile s median"] - r["compile s min"] for r in rs],
                         [r["compile s max"] - r["compile s median"] for r in rs]], fmt=style, capsize=3, label=label)
    for ax, title, ylabel in ((a, "nodes", "nodes"), (b, "compile time (median, min-max)", "seconds")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("objects")
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
    a.legend(fontsize=6)
    b.legend(fontsize=7)
    fig.suptitle("Per-draw state: lights re-specified between draws (placements), lit per vertex", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--counts", type=int, nargs="+", default=[1, 10, 100])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "docs")
    args = ap.parse_args()
    print(machine_line(), flush=True)
    rows = [measure(n, k, args.runs) for k in ("none", "1", "3") for n in args.counts]
    keys = list(rows[0])
    with open(args.out / "chart-per-draw-nodes.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    chart(rows, args.out / "chart-per-draw-nodes.png")
    print_table(rows)
    print(machine_line("end"))


if __name__ == "__main__":
    main()
