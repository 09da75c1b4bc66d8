"""One reference render of the bench sphere, for counting its instructions (load-free, serial).

    OPENBLAS_NUM_THREADS=1 GL_LIGHTING_THREADS=1 valgrind --tool=callgrind \\
        .venv/bin/python tests/bench/bench_reference_instructions.py {512|1080} N

renders once to warm up, then N times: the count with N = 2 less the count with N = 0, halved,
is one render's instructions (the 512² case with 2 lights, the 1080p one with 8 mixed lights,
as bench_reference.py). Wall-clock ratios to llvmpipe need a quiet machine; instruction counts
do not (they leave out the work spread over the second core).
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_reference as br  # noqa: E402
from common import machine_line  # noqa: E402
from gl_lighting.core import render  # noqa: E402
from gl_lighting.core.scene import scene_from_dict  # noqa: E402


def main():
    size, n = sys.argv[1], int(sys.argv[2])
    scene = scene_from_dict(br.sphere_scene((512, 512), br.TWO_LIGHTS) if size == "512"
                            else br.sphere_scene((1920, 1080), br.MIXED))
    render.render(scene, "smooth")
    for _ in range(n):
        render.render(scene, "smooth")


if __name__ == "__main__":
    print(machine_line(), flush=True)  # outside the count: N = 0 pays it too
    main()
    print(machine_line("end"))
