"""Editing GL state in Blender: RNA properties with GL's limits over the stored state
(properties.py); operators by job (operators.py: Apply, Remove, Compile; light_operators.py;
render_operators.py; file_operators.py; presets_menu.py), what Apply and Remove do
(apply_remove.py), live recompiles on structural edits (live_updates.py), keyframes kept on the
stored state (animation.py), progress for long compiles (progress.py) and the panels (panels/)."""
