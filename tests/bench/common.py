"""What several bench scripts share: the line saying where and under what load a run ran, the
plain Emission baseline material, the interleaved render timing against it, the "N quads sharing
K states" scene, and the printed table.

Import it from a script run as `python tests/bench/<script>.py` (its folder is on sys.path).
"""
from __future__ import annotations

import copy
import datetime
import importlib.metadata
import importlib.util
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _memory_gib() -> str:
    try:
        kib = next(int(l.split()[1]) for l in Path("/proc/meminfo").read_text().splitlines()
                   if l.startswith("MemTotal:"))
        return f"{kib / 2**20:.1f} GiB"
    except (OSError, StopIteration, ValueError):
        return "? GiB"


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "none"


def _tree_commit() -> str:
    """The commit of the gl_lighting being measured: the tree PYTHONPATH resolves it to (found
    without importing it), "+dirty" when that tree has uncommitted changes."""
    spec = importlib.util.find_spec("gl_lighting")
    where = Path(spec.origin).resolve().parent if spec and spec.origin else ROOT
    try:
        run = lambda *a: subprocess.run(["git", "-C", str(where), *a], capture_output=True,  # noqa: E731
                                        text=True, timeout=10).stdout.strip()
        commit = run("rev-parse", "--short", "HEAD")
        dirty = run("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return f"{where} (no git)"
    return f"{where} at {commit or '?'}{'+dirty' if dirty else ''}"


def machine_line(when: str = "start") -> str:
    """Where and under what load a bench ran, for its output (print it at the start and the end
    of a run): the CPU model and count, memory, the versions measured, the 1/5/15-minute load
    average, UTC time and the commit of the gl_lighting tree. Numbers without it cannot be
    compared across runs on a shared machine (issue 14)."""
    load = " / ".join(f"{x:.2f}" for x in os.getloadavg())
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")
    threads = " ".join(f"{k}={os.environ[k]}" for k in ("GL_LIGHTING_THREADS", "OPENBLAS_NUM_THREADS")
                       if k in os.environ)
    kept = sys.modules.get("gl_lighting.core.allocator")
    memory = "this process keeps freed memory (core/allocator.py)" if kept and kept._DONE and kept._DONE[0] else \
        "this process's allocator as glibc sets it"
    return (f"[bench {when}] {now}; load {load}; {os.cpu_count()} x {_cpu_model()}, {_memory_gib()}; "
            f"Python {platform.python_version()}, numpy {_version('numpy')}, bpy {_version('bpy')}"
            f"{'; ' + threads if threads else ''}; {memory}; gl_lighting {_tree_commit()}")


def compile_bytecode(pythonpath: str) -> list[str]:
    """Write current bytecode for every gl_lighting tree on this PYTHONPATH, as installing a
    package does. Where Python writes none itself (PYTHONDONTWRITEBYTECODE, as on these machines)
    each process would otherwise compile the package's ~60 modules again (parsing is ~20 % of a
    small check's instructions), a cost no installed copy pays. Returns the trees compiled."""
    import compileall

    done = []
    for entry in filter(None, pythonpath.split(os.pathsep)):
        tree = Path(entry) / "gl_lighting"
        if tree.is_dir():
            compileall.compile_dir(str(tree), quiet=1, workers=0)
            done.append(str(tree))
    return done


def plain_emission_material():
    """The baseline: one Emission node (strength 1) into the output, nothing else; emission
    sampling off in Cycles as on the GL materials, so both cost the same outside the surface."""
    import bpy

    from gl_lighting.blender import stored_state

    plain = bpy.data.materials.new("plain emission")
    nt = stored_state.node_tree(plain)
    nt.nodes.clear()
    em, out = nt.nodes.new("ShaderNodeEmission"), nt.nodes.new("ShaderNodeOutputMaterial")
    em.inputs["Color"].default_value = (0.5, 0.4, 0.3, 1.0)
    em.inputs["Strength"].default_value = 1.0
    nt.links.new(em.outputs[0], out.inputs["Surface"])
    plain.cycles.emission_sampling = "NONE"
    return plain


def cycles_scene_with_baseline(scene_file: dict):
    """A fresh empty file holding `scene_file` built per pixel and set up for exact Cycles renders,
    and the plain Emission baseline beside it: (built scene, plain material, GL material)."""
    import bpy

    from gl_lighting.blender.scene_io import exact_render, importer
    from gl_lighting.core import scene as sc

    bpy.ops.wm.read_homefile(use_empty=True)
    built = importer.build_scene(sc.scene_from_dict(scene_file), method="pixel")
    exact_render.configure(built.scene, "cycles")
    return built, plain_emission_material(), built.objects[0].material_slots[0].material


def wear(objects, material, gl_modifier: bool = True) -> None:
    """Every object's first slot to `material`; without the GL modifier when `gl_modifier` is
    off (its evaluation per render is the per-vertex method's cost, not the baseline's)."""
    from gl_lighting.blender.nodegen import per_vertex

    for o in objects:
        o.material_slots[0].material = material
        if not gl_modifier:
            per_vertex.remove_modifier(o)


def interleaved_times(modes, use, measure, runs: int) -> dict[str, list[float]]:
    """Seconds of `measure()` for each mode, the modes alternated within each of `runs` rounds so
    that a change in the machine's load falls on all of them alike. `use(mode)` sets a mode up
    (not timed); each mode is measured once first, untimed, as a warm-up (kernels, shaders)."""
    for mode in modes:
        use(mode)
        measure()
    times = {m: [] for m in modes}
    for _ in range(runs):
        for mode in modes:
            use(mode)
            t = time.perf_counter()
            measure()
            times[mode].append(time.perf_counter() - t)
    return times


def quads_with_states(n: int, states: list, k: int) -> dict:
    """A scene file of n small quads of one material in a 10-wide grid, quad i drawn with
    states[i % k] (None: the scene's own state)."""
    if str(ROOT / "tests" / "blender") not in sys.path:
        sys.path.insert(0, str(ROOT / "tests" / "blender"))
    from blender_helpers import QUAD, scene_dict

    d = scene_dict(version=2)
    d["objects"] = [{"name": f"o{i}", "mesh": copy.deepcopy(QUAD), "material": "m", "state": states[i % k],
                     "transform": [{"translate": [(i % 10) * 0.2 - 1.0, (i // 10) * 0.2 - 1.0, 0.0]},
                                   {"scale": [0.08, 0.08, 0.08]}]} for i in range(n)]
    return d


def count_nodes(tree) -> int:
    """The nodes of a tree that do work (frames only group others on screen)."""
    return len([x for x in tree.nodes if x.bl_idname != "NodeFrame"])


def print_table(rows: list[dict]) -> None:
    """The rows as a Markdown table (as pasted into docs/benchmarks.md), floats to 3 places."""
    keys = list(rows[0])
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(f"{r[c]:.3f}" if isinstance(r[c], float) else str(r[c]) for c in keys) + " |")
