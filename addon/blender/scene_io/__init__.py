"""Scene files in and out of Blender, and exact renders: building a Blender scene from a scene
file (importer.py), reading the GL state back from a Blender scene (exporter.py), GL's eye space
and projection as Blender objects and cameras (space_mapping.py, bpy-free), and renders that
reproduce GL's pixel centres exactly (exact_render.py)."""
