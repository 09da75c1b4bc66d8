"""Editing GL state in Blender: RNA properties with GL's limits over the stored state
(properties.py), operators (operators.py), Apply and Remove (apply_remove.py), live recompiles
on structural edits (live_updates.py), keyframes kept on the stored state (animation.py) and the
panels (panels/)."""
