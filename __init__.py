# Blender loads the extension from the folder holding blender_manifest.toml; the code is in addon/.
# Only as a package (Blender's bl_ext.<repo>.<id>): pytest imports this file bare when the
# checkout's folder name is not a Python name (e.g. mktemp's tmp.XXXX), and a relative import
# would then fail every test's setup.
if __package__:
    from .addon import register, unregister  # noqa: F401
