"""core/allocator.py: the toolkit's own processes keep freed memory, so a render after the first
touches no fresh page; importing the core changes nothing (a user's process keeps its allocator)."""
from __future__ import annotations

import json
import os
import platform
import subprocess
import sys

import pytest

from gl_lighting.core import allocator

GLIBC = sys.platform.startswith("linux") and platform.libc_ver()[0] == "glibc"

SCRIPT = """
import resource, sys
from gl_lighting.core import allocator, render
from gl_lighting.core.scene import scene_from_dict
if sys.argv[1] == "keep":
    assert allocator.keep_freed_memory()
s = scene_from_dict({"format": "gl-lighting-scene", "version": 1, "viewport": [512, 512],
    "projection": {"perspective": [40.0, None, 1.0, 20.0]},
    "view": [{"look_at": {"eye": [0, 0, 4], "center": [0, 0, 0], "up": [0, 1, 0]}}],
    "lights": [{"position": [1, 1, 1, 0]}],
    "materials": {"m": {"front": {"specular": [1, 1, 1, 1], "shininess": 50}}},
    "objects": [{"name": "s", "material": "m", "mesh": {"sphere": {"radius": 1.2, "slices": 128, "stacks": 80}}}]})
for _ in range(3):
    render.render(s, "smooth")
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
render.render(s, "smooth")
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def _faults(mode: str) -> int:
    p = subprocess.run([sys.executable, "-c", SCRIPT, mode], capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, GL_LIGHTING_THREADS="1"))
    assert p.returncode == 0, p.stderr
    return int(p.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not GLIBC, reason="the allocator is tuned with glibc's mallopt only")
def test_a_render_after_the_first_touches_no_fresh_page_once_freed_memory_is_kept():
    kept, default = _faults("keep"), _faults("default")
    # the 512² sphere's render makes and frees ~10 MB of working arrays: glibc's default hands
    # much of it back and faults it in again (1,300-1,800 pages here); kept, it is reused (0-1
    # pages alone, up to ~70 beside the rest of the suite: Python's own arenas, code paged in)
    assert default > 300 and kept * 8 < default, (kept, default)


def test_keeping_freed_memory_is_done_once_and_says_whether_it_was():
    # in a process of its own: this one (pytest's) keeps the allocator it has
    code = ("from gl_lighting.core import allocator; a = allocator.keep_freed_memory(); "
            "print(a, allocator.keep_freed_memory() is a)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == [str(GLIBC), "True"]
    assert not allocator._DONE  # importing the module set nothing here


@pytest.mark.skipif(not hasattr(os, "fork"), reason="the check forks its reference only where it can")
def test_a_check_keeps_freed_memory_in_its_forked_reference_only():
    # the parent is where Blender will run (its large callocs are cheaper from fresh pages): its
    # allocator is left as it was, the child's (the reference alone) keeps freed memory
    code = """
import json
from gl_lighting import checker
from gl_lighting.core import allocator, forked
from gl_lighting.core.scene import scene_from_dict
s = scene_from_dict({"format": "gl-lighting-scene", "version": 1, "viewport": [32, 32],
    "lights": [{"position": [0, 0, 1, 0]}], "objects": [{"name": "c", "mesh": {"cube": {"size": 1}}}]})
ref = checker._start_reference(s, "smooth")
assert isinstance(ref.job, forked.Forked)
print(json.dumps([allocator._DONE, int(ref.result()[2].coverage.sum())]))
"""
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env=dict(os.environ, GL_LIGHTING_THREADS="2"))
    assert p.returncode == 0, p.stderr
    done, covered = json.loads(p.stdout.strip().splitlines()[-1])
    assert done == [] and covered > 0
