"""tests/ itself on sys.path for the shared helpers (mesa_gl, random_scenes); the package under
test is the installed gl_lighting (`make test` installs it in editable mode)."""
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))


@pytest.fixture(autouse=True, scope="session")
def group_cache(tmp_path_factory):
    """The state-key groups' disk cache (blender/nodegen/group_cache.py) in a folder of this run's
    own, for every check this run starts (in this process or a child): the first check of a key
    builds its group, later ones append it, and nothing is read from or left in the user's cache."""
    before = os.environ.get("GL_LIGHTING_CACHE")
    os.environ["GL_LIGHTING_CACHE"] = str(tmp_path_factory.mktemp("group-cache"))
    yield os.environ["GL_LIGHTING_CACHE"]
    if before is None:
        os.environ.pop("GL_LIGHTING_CACHE", None)
    else:
        os.environ["GL_LIGHTING_CACHE"] = before


@pytest.fixture(scope="session")
def gl():
    """The process-wide Mesa context; a skip naming libosmesa6 where OSMesa is missing, a failure
    instead under GL_LIGHTING_REQUIRE_MESA=1 (as `make test` and CI run)."""
    import mesa_gl

    try:
        return mesa_gl.context()
    except mesa_gl.MesaUnavailable as e:
        if os.environ.get("GL_LIGHTING_REQUIRE_MESA") == "1":
            pytest.fail(f"Mesa is required here (GL_LIGHTING_REQUIRE_MESA=1): {e}")
        pytest.skip(f"the Mesa tests need OSMesa: {e}")
