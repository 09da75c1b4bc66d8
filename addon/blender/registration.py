"""Registering classes and modules: all or nothing, in order, undone in reverse; errors are never
swallowed."""
import bpy


def register_classes(classes) -> None:
    done = []
    try:
        for cls in classes:
            bpy.utils.register_class(cls)
            done.append(cls)
    except Exception:
        for cls in reversed(done):
            bpy.utils.unregister_class(cls)
        raise


def unregister_classes(classes) -> None:
    for cls in reversed(classes):
        if cls.is_registered:
            bpy.utils.unregister_class(cls)


def register_modules(modules) -> None:
    """Each module's register(); if one fails, the ones already registered are undone."""
    done = []
    try:
        for module in modules:
            module.register()
            done.append(module)
    except Exception:
        for module in reversed(done):
            module.unregister()
        raise


def unregister_modules(modules) -> None:
    for module in reversed(modules):
        module.unregister()
