"""Cost of keeping keys on the stored state (editing/animation.py), which runs on every frame
change (a scan of every animated object, material and scene) and every depsgraph update (only
the updated IDs).

    PYTHONPATH=<pkgs> python tests/bench/bench_key_moves.py [--ids N] [--repeats R]

Prints milliseconds; asserts nothing about time. Aim: the per-frame scan of 300 animated IDs
well under a frame of playback at 24 fps (42 ms).
"""
import argparse
import time

import bpy

import gl_lighting
from gl_lighting.blender import stored_state
from gl_lighting.blender.editing import animation

from common import machine_line


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ids", type=int, default=150, help="animated materials, and as many animated objects")
    ap.add_argument("--repeats", type=int, default=50)
    args = ap.parse_args()
    print(machine_line(), flush=True)
    gl_lighting.register()
    bpy.ops.wm.read_homefile(use_factory_startup=True)
    mats = []
    for i in range(args.ids):
        m = bpy.data.materials.new(f"m{i}")
        stored_state.ensure_material(m)
        m.keyframe_insert('["gl_front_diffuse"]', frame=1)
        mats.append(m)
        o = bpy.data.objects.new(f"o{i}", None)
        bpy.context.collection.objects.link(o)
        o["gl_emptyish"] = 1.0
        o.keyframe_insert('["gl_emptyish"]', frame=1)
    t = time.perf_counter()
    for _ in range(args.repeats):
        animation.move_all_keys()
    scan = (time.perf_counter() - t) / args.repeats
    for m in mats[:10]:
        m.gl_material.front_diffuse_rgb = (0.3, 0.2, 0.1)
        m.keyframe_insert("gl_material.front_diffuse_rgb", frame=5)
    t = time.perf_counter()
    moved = animation.move_all_keys()
    move = time.perf_counter() - t
    print(f"per-frame scan of {2 * args.ids} animated IDs, nothing to move: {scan * 1e3:.2f} ms")
    print(f"moving {moved} front F-curves (10 materials x RGB) onto the stored state: {move * 1e3:.1f} ms")
    print(machine_line("end"))


if __name__ == "__main__":
    main()
