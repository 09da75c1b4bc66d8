"""The Blender layer: the only code that imports bpy. Each module brings its own `classes`.

Modules are imported inside register() so that bpy-free modules of this package (key.py,
mapping.py) can be imported without Blender.
"""


def _modules():
    from . import ops, props

    return (props, ops)


def register():
    for module in _modules():
        module.register()


def unregister():
    for module in reversed(_modules()):
        module.unregister()
