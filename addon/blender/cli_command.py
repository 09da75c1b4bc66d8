"""`blender -c gl_lighting check|render|validate|import-trace|demo ...`: the toolkit's commands
through Blender's command-line API (bpy.utils.register_cli_command, Blender 4.2+), registered
with the extension, so an installed extension needs no separate Python with the bpy wheel.

Blender passes the arguments after the command's id; the return value is the exit status (0,
1, 2 as `python -m gl_lighting`). Blender's -c implies --background."""
import bpy

COMMAND = "gl_lighting"

_handle = None  # Blender's opaque handle, needed to unregister


def execute(argv) -> int:
    """The command's callback: argv is every argument after `-c gl_lighting`."""
    from .. import cli

    try:
        return cli.main(list(argv), prog=f"blender -c {COMMAND}", in_blender=True)
    except SystemExit as e:  # argparse: --help (0) or a bad option (2); Blender would print a traceback
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 2)


def register():
    global _handle
    register_cli = getattr(bpy.utils, "register_cli_command", None)  # Blender 4.2+
    if register_cli is not None and _handle is None:
        _handle = register_cli(COMMAND, execute)


def unregister():
    global _handle
    if _handle is not None:
        bpy.utils.unregister_cli_command(_handle)
        _handle = None


def handle():
    """The registered command's handle (None when not registered), for tests and diagnostics."""
    return _handle
