"""`python -m gl_lighting ...`: the headless toolkit's commands."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

DEFAULT_SCENE = Path(__file__).resolve().parent.parent / "presets" / "scenes" / "redbook-5-2-sphere.json"


CHECK_EPILOG = """\
exit status:
  0  every check within tolerance
  1  some check beyond tolerance (and none that could not run)
  2  some check could not run (a refusal, a missing file, a worker that died twice), or bad options

Several tasks (inputs x methods x engines x frames) write
OUT/<scene>/[<method>-<engine>/][frame-NNNN/]report.json and OUT/summary.json, one row per task
(docs/report.schema.json).

Inside Blender, with the extension installed: blender -c gl_lighting check ... (docs/python-api.md)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        """One line, as every other refusal (argparse would print the usage first)."""
        self.exit(2, f"error: {message} (see {self.prog} --help)\n")


def _parser(prog: str = "python -m gl_lighting") -> argparse.ArgumentParser:
    p = _Parser(prog=prog, description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render", help="render a scene file")
    r.add_argument("scene", type=Path)
    r.add_argument("--engine", choices=["reference"], default="reference",
                   help="reference = the numpy evaluator of GL 2.1 lighting")
    r.add_argument("--method", choices=["smooth", "flat", "pixel"], default=None,
                   help="smooth/flat = what GL shows (default: the scene's shade_model); "
                        "pixel = per-pixel lighting, a labelled deviation from GL")
    r.add_argument("--out", type=Path, required=True, help="OUT.png (8-bit) or OUT.npy (float32 H×W×4, row 0 = top)")
    v = sub.add_parser("validate", help="check scene files against GL's rules (the meshes are sized, not built)")
    v.add_argument("scenes", type=Path, nargs="+")
    c = sub.add_parser("check", help="render scenes in Blender (bpy) and compare them with the reference",
                       formatter_class=argparse.RawDescriptionHelpFormatter, epilog=CHECK_EPILOG)
    c.add_argument("scene", nargs="*", metavar="INPUT",
                   help="scene files (.json), .blend files authored with the add-on's panels (GL state read back "
                        "into OUT/scene.json and checked), folders of them, or glob patterns ('scenes/**/*.json')")
    c.add_argument("--engine", default=None, metavar="cycles|eevee[,...]",
                   help="Blender's render engine(s), comma-separated: cycles = the exact oracle (CPU, the default); "
                        "eevee = visual parity (half-float film; on a machine without a GPU it runs on Mesa llvmpipe)")
    c.add_argument("--method", default=None, metavar="smooth|vertex|flat|pixel[,...]",
                   help="method(s), comma-separated; default: the scene's shade_model (a .blend: the method it "
                        "compiles). smooth (= vertex): GL's per-vertex lighting, colours interpolated; flat: the "
                        "provoking vertex's colour; pixel: per-pixel lighting, a labelled deviation from GL")
    c.add_argument("--frames", default=None, metavar="LIST",
                   help="check each .blend at these frames (1-250, 1,5,10-20): keyed GL fields and transforms "
                        "evaluated at the frame, the reference from the scene exported there; a task and a "
                        "frame-NNNN/ folder per frame. A scene file (.json) is one GL frame with nothing "
                        "animated: it is checked once (default: the frame each .blend was saved at)")
    c.add_argument("--size", default=None, help="WIDTHxHEIGHT to render instead of the scene's viewport")
    c.add_argument("--out", type=Path, required=True, help="directory for report.json, side_by_side.png, blender.exr")
    c.add_argument("--tolerance", type=float, default=None, help="max error in 1/255 on interior pixels "
                                                                 "(default: 0.5 for Cycles, 1 for EEVEE)")
    c.add_argument("--normal-source", choices=["gl", "blender"], default="gl",
                   help="gl = the scene's normals (exact); blender = Blender's interpolated unit Normal")
    c.add_argument("--allow-no-lights", action="store_true", help="check a lit scene without any enabled light")
    c.add_argument("--materials", type=Path, default=None, metavar="LIBRARY",
                   help="check a material library instead of scenes: a presets file, a folder of them, a .mtl or a "
                        ".blend; every material on the --sphere under the --rig, by each --method and --engine "
                        "(comma-separated); OUT/summary.json and OUT/contact_sheet.png (docs/libraries.md)")
    c.add_argument("--rig", default=None, metavar="FILE[:RIG]", help="with --materials: a lights presets file "
                   "(default: presets/lights/standard.json, teapots.c's light)")
    c.add_argument("--sphere", default=None, metavar="FILE[:NAME]", help="with --materials: a spheres presets file "
                   "(default: presets/spheres/standard.json)")
    c.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="run on N local worker processes (Dask), each importing bpy once (default 1: in this process)")
    c.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="send the tasks to a running Dask scheduler (tcp://host:8786) instead; its workers need "
                        "gl_lighting and bpy importable")
    c.add_argument("--task-timeout", type=float, default=None, metavar="SECONDS",
                   help="with --jobs > 1 or --scheduler: a task running longer ends its worker and is retried once "
                        "(default 600; 0: no limit)")
    c.add_argument("--resume", type=Path, default=None, metavar="DIR",
                   help="skip tasks whose report is in DIR (an earlier --out) with unchanged inputs: the scene's "
                        "content, method, engine, size, tolerance and the project's version")
    c.add_argument("--junit", type=Path, default=None, metavar="FILE",
                   help="also write JUnit XML: a test case per scene x method x engine x frame, failures with the "
                        "figures")
    c.add_argument("--no-progress", action="store_true",
                   help="no progress bar (one is drawn on a terminal for several tasks, with the tqdm package)")
    t = sub.add_parser("import-trace", help="a frame of an apitrace capture of a legacy GL program -> a scene file")
    t.add_argument("trace", type=Path, help="TRACE.trace, written by `apitrace trace`")
    t.add_argument("--out", type=Path, required=True, help="SCENE.json (version 2, one object per draw)")
    t.add_argument("--frame", type=int, default=None,
                   help="frame number, from 0 (default: the first frame that draws anything); frames end at "
                        "SwapBuffers, or glFlush/glFinish in a single-buffered program")
    t.add_argument("--call", type=int, default=None, help="import the frame holding call N, up to call N")
    d = sub.add_parser("demo", help="render the bundled default scene")
    d.add_argument("--out", type=Path, default=Path("build/demo"), help="directory for the report and images")
    for command in (r, v, c, t, d):
        command.add_argument("--memory-budget", default=None, metavar="SIZE",
                             help="refuse work estimated to need more memory than this, e.g. 8G (default: "
                                  "$GL_LIGHTING_MEMORY_BUDGET, else 4G; docs/limits.md)")
    return p


def main(argv=None, prog: str = "python -m gl_lighting", in_blender: bool = False) -> int:
    """The commands; argv without the program (default sys.argv[1:]). in_blender: run by
    `blender -c gl_lighting` (blender/cli_command.py), where worker processes cannot start
    (they need a Python with the bpy wheel and this package under its own name)."""
    args = _parser(prog).parse_args(argv)
    from .core import limits
    from .core.state import GLStateError

    try:
        limits.set_memory_budget(None if getattr(args, "memory_budget", None) is None  # import-trace has none
                                 else limits.parse_bytes("--memory-budget", args.memory_budget))
        if args.command == "render":
            if not in_blender:  # a process of its own, no Blender in it: freed memory kept (core/allocator.py)
                from .core import allocator

                allocator.keep_freed_memory()
            return _render(args.scene, args.method, args.out)
        if args.command == "validate":
            return _validate(args.scenes)
        if args.command == "check":
            from . import checker

            if args.materials is not None:
                from . import library_check

                return library_check.main(args)
            if not args.scene:
                print("error: check: give one or more scene files, or --materials LIBRARY", file=sys.stderr)
                return 2
            if in_blender and (args.jobs != 1 or args.scheduler is not None):
                option = "--scheduler" if args.scheduler is not None else f"--jobs {args.jobs}"
                print(f"error: {option}: worker processes need a Python with the bpy wheel (pip install bpy) and "
                      f"gl_lighting importable; inside Blender ({prog}) the checks run one after another: run "
                      "`python -m gl_lighting check ...` from such a Python for --jobs/--scheduler", file=sys.stderr)
                return 2

            return checker.main(args)
        if args.command == "demo":
            return _demo(args.out)
        if args.command == "import-trace":
            return _import_trace(args)
    except GLStateError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:  # checker.CheckError, exact_render.RenderError (demo)
        if isinstance(e, RecursionError):  # a bug, not a refusal
            raise
        print(f"error: {e}", file=sys.stderr)
        return 2
    except FileNotFoundError as e:
        print(f"error: {e.filename}: no such file", file=sys.stderr)
        return 2
    finally:
        limits.set_memory_budget(None)
    return 1


def out_error(out: Path, e: OSError) -> str:
    return f"error: --out = {str(out)!r}: cannot be written: {e.strerror or e}"


def _render(scene_path: Path, method, out: Path) -> int:
    from .core import imageio, render, scene

    if out.suffix not in (".png", ".npy"):
        print(f"error: --out {out}: the file must end in .png or .npy", file=sys.stderr)
        return 2
    if out.is_dir():
        print(f"error: --out = {str(out)!r}: is a directory; give a file name ending in .png or .npy", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    s = scene.load(scene_path)
    image = render.render(s, method)
    try:
        imageio.write_image(out, image.rgba)
    except OSError as e:
        print(out_error(out, e), file=sys.stderr)
        return 2
    shown = method or s.shade_model
    label = " (per-pixel: a deviation from GL's per-vertex lighting)" if shown == "pixel" else ""
    print(f"rendered {scene_path.name} with the reference, {shown}{label}, "
          f"{s.viewport[0]}x{s.viewport[1]} in {time.perf_counter() - t0:.2f} s -> {out}")
    return 0


def _import_trace(args) -> int:
    from .core.trace import TraceError
    from .core.trace.importer import import_to_file

    try:
        result = import_to_file(args.trace, args.out, args.frame, args.call)
    except TraceError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(result.summary(args.out))
    return 0


def _validate(paths) -> int:
    from .core import scene
    from .core.state import GLStateError

    bad = 0
    for path in paths:  # one bad file is reported and the rest are still checked
        try:
            scene.load(path)
            print(f"ok     {path}")
        except GLStateError as e:
            bad += 1
            print(f"error  {path}: {e}")
        except OSError as e:
            bad += 1
            print(f"error  {path}: {e.strerror or e}")
    return 1 if bad else 0


def _demo(out: Path) -> int:
    """The main job on the bundled default scene: the checker if bpy is here, else the reference."""
    try:
        import bpy  # noqa: F401
    except ImportError:
        print("bpy is not installed: rendering the reference only (pip install bpy for the Blender check)")
        return _render(DEFAULT_SCENE, None, out / (DEFAULT_SCENE.stem + ".png"))
    from . import checker

    result = checker.check(DEFAULT_SCENE, out)  # GL's own look: the scene's GL_SMOOTH, per vertex
    print(result.summary())
    print(f"report: {out / 'report.json'}\nside by side (Blender | reference | difference): {out / 'side_by_side.png'}")
    from . import library_check

    library_ok = library_check.demo(out / "library")  # the bundled material library, small tiles
    return 0 if result.ok and library_ok else 1
