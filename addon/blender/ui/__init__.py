"""The add-on's UI: Properties-editor panels (light, material, scene) and the 3D viewport's
'GL' sidebar tab. Each module registers its own `classes`; modules are registered in order
and unregistered in reverse. An error is never swallowed: what was registered is undone and
the error propagates."""
from . import properties, viewport

_MODULES = (properties, viewport)


def register():
    done = []
    try:
        for module in _MODULES:
            module.register()
            done.append(module)
    except Exception:
        for module in reversed(done):
            module.unregister()
        raise


def unregister():
    for module in reversed(_MODULES):
        module.unregister()
