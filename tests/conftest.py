"""tests/ itself on sys.path for the shared helpers (mesa_gl, random_scenes); the package under
test is the installed gl_lighting (`make test` installs it in editable mode)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
