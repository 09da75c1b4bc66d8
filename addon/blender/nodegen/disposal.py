"""Node groups a compile stops using are retired, not removed at once.

A compile often runs inside a depsgraph_update_post handler (a structural edit recompiles), and
removing an ID that the current update lists makes the next handler to read depsgraph.updates
crash Blender (seen: an abort in the keyframe handler's `update.id`). A retired group loses the
add-on's tag and has no users, so nothing finds it again and a saved file does not keep it;
sweep() removes retired groups from where that is safe: an operator, before it compiles.
"""
from __future__ import annotations

import bpy

from .. import stored_state

RETIRED = "gl_retired"


def retire(tree) -> None:
    for key in (stored_state.GL_TAG, stored_state.OWN_NAME):
        if key in tree:
            del tree[key]
    tree[RETIRED] = True
    tree.use_fake_user = False


def sweep() -> int:
    """Remove the retired groups nothing uses any more."""
    gone = [g for g in bpy.data.node_groups if g.get(RETIRED) and g.users == 0]
    for g in gone:
        bpy.data.node_groups.remove(g)
    return len(gone)
