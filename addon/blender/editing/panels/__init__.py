"""The add-on's UI: Properties-editor panels (light, material, scene) and the 3D viewport's
'GL' sidebar tab. Each module registers its own `classes`; modules are registered in order
and unregistered in reverse. An error is never swallowed: what was registered is undone and
the error propagates."""
from ...registration import register_modules, unregister_modules
from . import draw_state_tab, property_tabs, sidebar

_MODULES = (property_tabs, draw_state_tab, sidebar)


def register():
    register_modules(_MODULES)


def unregister():
    unregister_modules(_MODULES)
