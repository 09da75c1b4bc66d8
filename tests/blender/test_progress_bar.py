"""check over several tasks draws a progress bar on a terminal (tqdm), and only there: captured
or piped output is the result lines alone, as before."""
from __future__ import annotations

import fcntl
import os
import struct
import subprocess
import sys
import termios
from pathlib import Path

import pytest

from blender_helpers import require_bpy

require_bpy()
pytest.importorskip("tqdm", reason="the bar needs tqdm (the 'dask' extra)")

ROOT = Path(__file__).resolve().parents[2]
SCENES = [ROOT / "presets" / "scenes" / "redbook-5-2-sphere.json",
          ROOT / "presets" / "scenes" / "redbook-5-3-spotlight.json"]


def _run_with_terminal_stderr(*args):
    """The command with stderr on a pseudo-terminal (as in an interactive shell), stdout piped."""
    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # a terminal has a size
    try:
        run = subprocess.Popen([sys.executable, "-m", "gl_lighting", "check", *map(str, args)],
                               stdout=subprocess.PIPE, stderr=slave, text=True)
        os.close(slave)
        chunks = []
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:  # the terminal closes with the process
                break
            if not data:
                break
            chunks.append(data)
        out = run.stdout.read()
        assert run.wait(timeout=300) == 0, out
    finally:
        os.close(master)
    return out, b"".join(chunks).decode(errors="replace")


def test_a_bar_on_a_terminal_the_lines_unchanged(tmp_path):
    out, terminal = _run_with_terminal_stderr(*SCENES, "--size", "48x48", "--out", tmp_path / "bar")
    lines = [l for l in out.splitlines() if l.startswith("[")]
    assert [l.split("]")[0] + "]" for l in lines] == ["[1/2]", "[2/2]"]
    assert "0/2" in terminal and "1/2" in terminal and "task/s" in terminal  # tqdm's counter and unit
    assert "[1/2]" not in terminal  # the result lines stay on stdout


def test_no_bar_when_asked_or_when_stderr_is_not_a_terminal(tmp_path):
    _, terminal = _run_with_terminal_stderr(*SCENES, "--size", "48x48", "--out", tmp_path / "off", "--no-progress")
    assert "task" not in terminal
    piped = subprocess.run([sys.executable, "-m", "gl_lighting", "check", *map(str, SCENES), "--size", "48x48",
                            "--out", str(tmp_path / "piped")], capture_output=True, text=True, timeout=300)
    assert piped.returncode == 0 and "task/s" not in piped.stderr and "it/s" not in piped.stderr
