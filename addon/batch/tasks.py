"""A run's tasks: the inputs (files, folders, globs) expanded and crossed with the methods and
engines asked for and, for .blend files, the --frames asked for, each with its own report folder
and a key for --resume."""
from __future__ import annotations

import glob
import hashlib
import json
import re
from dataclasses import dataclass
from pathlib import Path

from ..checker import METHODS, METHOD_ALIASES, TOLERANCE_255, CheckError, _show, report_dir_name
from ..reporting import sha256_file
from ..version import VERSION

SUFFIXES = (".json", ".blend")
MAX_FRAME = 1048574  # Blender's MAXFRAME: scene.frame_current's upper bound
MAX_FRAMES = 100_000  # a typo (1-1000000) is refused, not queued as a million renders


@dataclass(frozen=True)
class Task:
    index: int
    input: str            # the path as given (or as found in a folder or glob)
    out: str              # this task's report folder
    method: str | None    # None: the scene's shade model (a .blend: the method it compiles)
    engine: str
    size: tuple | None
    tolerance: float | None
    normal_source: str
    allow_no_lights: bool
    key: str              # sha256 over what decides the result (for --resume)
    frame: int | None = None

    def label(self) -> str:
        frame = "" if self.frame is None else f" frame {self.frame}"
        return f"{Path(self.input).name} {self.method or 'default'} {self.engine}{frame}"

    def to_dict(self) -> dict:
        return {"key": self.key, "input": self.input, "method": self.method, "engine": self.engine,
                "size": list(self.size) if self.size else None, "frame": self.frame}


def split_list(option: str, text: str | None, allowed, aliases=None) -> list:
    """--method smooth,flat / --engine cycles,eevee: each name checked, duplicates dropped."""
    if text is None:
        return [None]
    names = []
    for name in (n.strip() for n in text.split(",")):
        name = (aliases or {}).get(name, name)
        if name not in allowed:
            alias = " (vertex = smooth)" if option == "--method" else ""
            if "," not in text:  # one name: the refusal as before there were lists
                raise CheckError(f"{option} {_show(name)}: must be one of {', '.join(allowed)}{alias}")
            raise CheckError(f"{option} = {_show(text)!r}: {_show(name)!r} must be one of {', '.join(allowed)}{alias}")
        if name not in names:
            names.append(name)
    return names


def parse_frames(text: str | None) -> list:
    """--frames 1-250 / 1,5,10-20: frame numbers in the order given, repeats dropped ([None]
    without --frames: the frame each .blend was saved at). A range runs upwards, both ends in."""
    if text is None:
        return [None]
    rule = f"frame numbers and ranges, comma-separated (e.g. 1-250 or 1,5,10-20), each in [0, {MAX_FRAME}]"
    frames, seen = [], set()
    for part in (p.strip() for p in text.split(",")):
        ends = [e.strip() for e in part.split("-")]
        if not (1 <= len(ends) <= 2 and all(re.fullmatch("[0-9]{1,12}", e) for e in ends)):
            raise CheckError(f"--frames = {_show(text)!r}: {_show(part)!r} is not a frame or a range; give {rule}")
        first, last = int(ends[0]), int(ends[-1])
        if last > MAX_FRAME:
            raise CheckError(f"--frames = {_show(text)!r}: {last} is past Blender's last frame; give {rule}")
        if last < first:
            raise CheckError(f"--frames = {_show(text)!r}: {part!r} runs backwards; a range is FIRST-LAST with "
                             f"FIRST <= LAST")
        if len(frames) + last - first >= MAX_FRAMES:
            raise CheckError(f"--frames = {_show(text)!r}: more than {MAX_FRAMES} frames (one check each)")
        new = [f for f in range(first, last + 1) if f not in seen]
        frames += new
        seen.update(new)
    return frames


def expand_inputs(inputs) -> list[Path]:
    """Files as given; a folder: its *.json and *.blend files (not recursive); anything else with
    glob characters: a pattern (** recursive). Order kept, repeats dropped. A pattern matching
    nothing, or a folder without scenes, is an error naming it; a missing plain file is left to
    its task (reported as could not run, as before)."""
    found = []
    for text in map(str, inputs):
        p = Path(text)
        if p.is_dir() and p.suffix.lower() not in SUFFIXES:  # 'x.blend/' is refused by its task, as before
            hits = sorted(q for q in p.iterdir() if q.suffix.lower() in SUFFIXES and q.is_file())
            if not hits:
                raise CheckError(f"{text} = 'a folder': holds no scene file (*.json) or .blend file")
        elif glob.has_magic(text) and not p.exists():
            hits = sorted(Path(h) for h in glob.glob(text, recursive=True))
            hits = [h for h in hits if h.suffix.lower() in SUFFIXES and h.is_file()]
            if not hits:
                raise CheckError(f"{text} = 'a pattern': matches no scene file (*.json) or .blend file")
        else:
            hits = [p]
        for h in hits:
            if h not in found:
                found.append(h)
    return found


def task_key(path: Path, method, engine, size, tolerance, normal_source, allow_no_lights, frame=None) -> str:
    content = None  # a missing or unreadable input, or not a regular file (a FIFO is never read here)
    if path.is_file():
        try:
            content = sha256_file(path)
        except OSError:
            pass
    fields = {"sha256": content, "method": method, "engine": engine, "size": list(size) if size else None,
              "tolerance": tolerance, "normal_source": normal_source, "allow_no_lights": allow_no_lights,
              "gl_lighting": VERSION}
    if frame is not None:  # keys of runs without --frames stay as they were
        fields["frame"] = frame
    return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()


def make_tasks(args, size) -> list[Task]:
    """The tasks of `check` (args from cli.py). Report folders: --out itself for one task;
    --out/<scene name>/ for several inputs; /<method>-<engine>/ below that for a matrix; with
    --frames, /frame-NNNN/ below that for each frame of a .blend. A scene file is one GL frame
    (nothing in it can change with time), so it is one task whatever --frames says."""
    from ..checker import check_tolerance

    methods = split_list("--method", args.method, METHODS, METHOD_ALIASES)
    engines = split_list("--engine", args.engine, tuple(TOLERANCE_255))
    engines = ["cycles" if e is None else e for e in engines]
    tolerance = check_tolerance(args.tolerance)
    paths = expand_inputs(args.scene)
    if len(paths) > 1 and len({report_dir_name(p) for p in paths}) < len(paths):
        raise CheckError("check: two scenes share a file name, so their reports would overwrite each other")
    frames = parse_frames(getattr(args, "frames", None))
    matrix = len(methods) * len(engines) > 1
    tasks = []
    for path in paths:
        base = Path(args.out) / report_dir_name(path) if len(paths) > 1 else Path(args.out)
        for method in methods:
            for engine in engines:
                out = base / f"{method or 'default'}-{engine}" if matrix else base
                for frame in frames if is_blend(path) else [None]:
                    where = out if frame is None else out / f"frame-{frame:04d}"
                    tasks.append(Task(len(tasks), str(path), str(where), method, engine, size, tolerance,
                                      args.normal_source, args.allow_no_lights,
                                      task_key(path, method, engine, size, tolerance, args.normal_source,
                                               args.allow_no_lights, frame), frame))
    return tasks


def is_blend(path) -> bool:
    return Path(path).suffix.lower() == ".blend"


def scene_files_ignoring_frames(args, tasks) -> list[str]:
    """The scene files of a run given --frames: each is checked once (one GL frame)."""
    if getattr(args, "frames", None) is None:
        return []
    return list(dict.fromkeys(t.input for t in tasks if not is_blend(t.input)))
