"""Build the asset library: dist/gl_lighting_assets.blend and dist/blender_assets.cats.txt from
presets/materials (gl_lighting.asset_library; docs/libraries.md). Needs bpy; not part of `make test`.

    python tools/build_assets.py [--out dist] [--preview 128]
"""
import argparse
import sys
from pathlib import Path

try:
    import gl_lighting  # noqa: F401  (the venv's editable install, or PYTHONPATH)
except ImportError:  # run from a checkout without an install
    raise SystemExit("error: gl_lighting is not importable: install the project (make demo does) or set PYTHONPATH")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=Path("dist"))
    p.add_argument("--preview", type=int, default=128, help="preview size in pixels (8 to 1024)")
    p.add_argument("--library", type=Path, default=None, help="default: presets/materials")
    args = p.parse_args()
    from gl_lighting import asset_library
    from gl_lighting.core.state import GLStateError

    try:
        r = asset_library.build(args.out, args.preview, args.library)
    except (RuntimeError, GLStateError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{r['materials']} GL materials in {len(r['files'])} catalogs ({', '.join(r['files'])}), previews "
          f"{r['preview']} px (their check: max {r['worst_max_error_255']:.4f}/255), {r['seconds']['total']:.1f} s\n"
          f"asset library: {r['blend']}\ncatalogs: {r['catalogs']}\n"
          "add its folder in Preferences > File Paths > Asset Libraries (docs/libraries.md)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
