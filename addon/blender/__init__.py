"""The Blender layer: the only code that imports bpy. Each module brings its own `classes`.

Modules are imported inside register() so that bpy-free modules of this package (key.py,
mapping.py) can be imported without Blender. Order: the data model's RNA front (rna) before
the operators and panels that use it, the live-update handlers last; unregister() runs in
reverse. register() never swallows an exception: if a module fails, the ones already
registered are unregistered again and the error propagates.
"""


def _modules():
    from . import live, ops, props, rna, ui

    return (props, rna, ops, ui, live)


def register():
    from .registration import register_modules

    register_modules(_modules())


def unregister():
    from .registration import unregister_modules

    unregister_modules(_modules())
