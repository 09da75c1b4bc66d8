"""The Blender layer: the only code that imports bpy. Each module brings its own `classes`."""

modules = ()


def register():
    for module in modules:
        module.register()


def unregister():
    for module in reversed(modules):
        module.unregister()
