"""`python -m gl_lighting ...`: the headless toolkit's commands."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

DEFAULT_SCENE = Path(__file__).resolve().parent.parent / "presets" / "scenes" / "redbook-5-2-sphere.json"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m gl_lighting", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render", help="render a scene file")
    r.add_argument("scene", type=Path)
    r.add_argument("--engine", choices=["reference"], default="reference",
                   help="reference = the numpy evaluator of GL 2.1 lighting")
    r.add_argument("--method", choices=["smooth", "flat", "pixel"], default=None,
                   help="smooth/flat = what GL shows (default: the scene's shade_model); "
                        "pixel = per-pixel lighting, a labelled deviation from GL")
    r.add_argument("--out", type=Path, required=True, help="OUT.png (8-bit) or OUT.npy (float32 H×W×4, row 0 = top)")
    v = sub.add_parser("validate", help="check scene files against GL's rules")
    v.add_argument("scenes", type=Path, nargs="+")
    d = sub.add_parser("demo", help="render the bundled default scene")
    d.add_argument("--out", type=Path, default=Path("build/demo/redbook-5-2-sphere.png"))
    return p


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    from .core.state import GLStateError

    try:
        if args.command == "render":
            return _render(args.scene, args.method, args.out)
        if args.command == "validate":
            return _validate(args.scenes)
        if args.command == "demo":
            return _render(DEFAULT_SCENE, None, args.out)
    except GLStateError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except FileNotFoundError as e:
        print(f"error: {e.filename}: no such file", file=sys.stderr)
        return 2
    return 1


def _render(scene_path: Path, method, out: Path) -> int:
    from .core import imageio, render, scene

    if out.suffix not in (".png", ".npy"):
        print(f"error: --out {out}: the file must end in .png or .npy", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    s = scene.load(scene_path)
    image = render.render(s, method)
    imageio.write_image(out, image.rgba)
    shown = method or s.shade_model
    label = " (per-pixel: a deviation from GL's per-vertex lighting)" if shown == "pixel" else ""
    print(f"rendered {scene_path.name} with the reference, {shown}{label}, "
          f"{s.viewport[0]}x{s.viewport[1]} in {time.perf_counter() - t0:.2f} s -> {out}")
    return 0


def _validate(paths) -> int:
    from .core import scene
    from .core.state import GLStateError

    bad = 0
    for path in paths:
        try:
            scene.load(path)
            print(f"ok     {path}")
        except (GLStateError, FileNotFoundError) as e:
            bad += 1
            print(f"error  {path}: {e}")
    return 1 if bad else 0
