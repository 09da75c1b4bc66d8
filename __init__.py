# Blender loads the extension from the folder holding blender_manifest.toml; the code is in addon/.
from .addon import register, unregister  # noqa: F401
