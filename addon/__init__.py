"""GL fixed-function lighting: the numpy core (gl_lighting.core) and the Blender layer.

Importing this package never imports bpy; only register() does, so the core runs headless.
"""


def register():
    from . import blender

    blender.register()


def unregister():
    from . import blender

    blender.unregister()
