"""The Blender layer: the only code that imports bpy. Three jobs, one sub-package each, around
the state they share:

- stored_state.py: the GL state as ID properties on Blender's own IDs (lights, materials, the
  scene), the one source of truth (docs/architecture.md);
- nodegen/: compiling that state into nodes (a state key, one group per key, drivers);
- scene_io/: scene files in and out, and exact renders;
- editing/: RNA properties with GL's limits, operators, live recompiles, panels;
- cli_command.py: `blender -c gl_lighting ...`, the toolkit's commands in Blender's command line.

Modules are imported inside register() so that the bpy-free ones (nodegen/key.py,
scene_io/space_mapping.py) can be imported without Blender. Each module brings its own
`classes`. Order: the stored state and its RNA front before the operators and panels that use
them, the live-update and animation handlers last; unregister() runs in reverse. register() never swallows an
exception: if a module fails, the ones already registered are unregistered again and the error
propagates.
"""

# Modules renamed when the layer was grouped into sub-packages (0.1.0): scripts written against
# the old flat names (`from gl_lighting.blender import adopt`) keep working, with a warning that
# names the new place.
MOVED = {
    "adopt": "editing.apply_remove", "compiler": "nodegen.compiler", "drivers": "nodegen.drivers",
    "equation": "nodegen.equation", "key": "nodegen.key", "live": "editing.live_updates",
    "mapping": "scene_io.space_mapping", "nodes": "nodegen.builder", "ops": "editing.operators",
    "props": "stored_state", "render_exact": "scene_io.exact_render", "rna": "editing.properties",
    "scene_export": "scene_io.exporter", "scene_import": "scene_io.importer", "stash": "nodegen.user_nodes",
    "uber": "nodegen.uber", "vertex": "nodegen.per_vertex", "ui": "editing.panels",
}


def __getattr__(name):
    if name not in MOVED:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib
    import warnings

    new = f"{__name__}.{MOVED[name]}"
    warnings.warn(f"{__name__}.{name} is now {new}", DeprecationWarning, stacklevel=2)
    return importlib.import_module(new)


def _modules():
    from . import cli_command, stored_state
    from .editing import (animation, draw_state_props, file_operators, light_operators, live_updates, operators,
                          panels, presets_menu, properties, render_operators, trace_operators)

    return (stored_state, properties, draw_state_props, light_operators, operators, render_operators, file_operators,
            trace_operators, presets_menu, panels, live_updates, animation, cli_command)


def register():
    from .registration import register_modules

    register_modules(_modules())


def unregister():
    from .registration import unregister_modules

    unregister_modules(_modules())
