"""State-key groups kept on disk from one check to the next, as Mesa keeps compiled shaders in its
disk cache: a group is a function of its state key, the code that emits it and the Blender that
runs it, so a group built once can be appended from a .blend instead of being built again.
Building costs the square of the group's size (every node and link added is a whole update of
its tree: 0.15-0.2 s of a 25-object check for its three key groups); appending takes ~5 ms a group.

Only groups built under builder.without_layout() (headless checks, whose file nobody opens) are
kept: a laid-out group, the artist's, is always built. The folder is $GL_LIGHTING_CACHE, else
the installed extension's user folder (group-cache), else $XDG_CACHE_HOME/gl-lighting
(~/.cache/gl-lighting); GL_LIGHTING_CACHE=off keeps nothing. Under it
one folder per Blender version and digest of this package's source, so an edit of the code or
another Blender never reads a group the old one built (the three folders used last are kept).
A file that cannot be read or written is passed over: the group is built, as without a cache.
The folder also keeps small values measured once per Blender build (kept_value, keep_value)."""
from __future__ import annotations

import functools
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import bpy

from .. import stored_state
from . import builder
from .key import KEY_PROP, StateKey

CACHE_ENV = "GL_LIGHTING_CACHE"
FORMAT = 1  # a new number leaves every group kept before

# the groups this process appended from the cache, for the check's report: by session_uid, which
# Blender never gives twice in a process (a pointer is reused once a new file frees the old groups)
_APPENDED: set[int] = set()


@functools.cache
def _source_digest() -> str:
    package = Path(__file__).resolve().parents[2]  # the add-on's package: the emitters and what they read
    h = hashlib.sha256(f"{FORMAT} {bpy.app.version_string}".encode())
    for path in sorted(package.rglob("*.py")):
        h.update(path.relative_to(package).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def folder() -> Path | None:
    """Where this code's groups are kept, or None (GL_LIGHTING_CACHE=off)."""
    value = os.environ.get(CACHE_ENV, "")
    if value.lower() in ("off", "0", "no", "false"):
        return None
    base = Path(value) if value else _default_base()
    return base.expanduser().absolute() / f"{_PREFIX}{bpy.app.version_string.split()[0]}-{_source_digest()}"


def _default_base() -> Path:
    """An installed extension's own user folder (Blender gives each one for its files); the
    toolkit's ($XDG_CACHE_HOME or ~/.cache)/gl-lighting otherwise."""
    parts = (__package__ or "").split(".")
    if parts[0] == "bl_ext" and len(parts) >= 3:
        try:
            return Path(bpy.utils.extension_path_user(".".join(parts[:3]), path="group-cache"))
        except (ValueError, RuntimeError):
            pass
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "gl-lighting"


_PREFIX = "blender-"
KEEP_FOLDERS = 3  # of other code or another Blender: the most recently used kept, older ones removed


def _prune(where: Path) -> None:
    """When a new folder is made, the older folders of this cache (other code, another Blender)
    beyond KEEP_FOLDERS go: each edit of the package makes a new one."""
    try:
        others = sorted((f for f in where.parent.iterdir() if f.is_dir() and f.name.startswith(_PREFIX)
                         and f != where), key=lambda f: f.stat().st_mtime, reverse=True)
    except OSError:
        return
    for old in others[KEEP_FOLDERS - 1:]:
        shutil.rmtree(old, ignore_errors=True)


def _file(where: Path, text: str, tree_type: str) -> Path:
    return where / (hashlib.sha256(f"{tree_type} {text}".encode()).hexdigest()[:32] + ".blend")


def build(key: StateKey, build_group, tree_type: str):
    """build_group(key)'s group: appended from the cache where it was kept, else built (and kept
    when built without layout)."""
    where = folder() if not builder.layout_enabled() else None
    if where is None:
        return build_group(key)
    text = key.canonical().to_json()
    path = _file(where, text, tree_type)
    group = _append(path, text, tree_type) if path.exists() else None
    if group is None:
        group = build_group(key)
        _keep(group, path)
    else:
        _APPENDED.add(group.session_uid)
    return group


def appended(group) -> bool:
    """The group was appended from the cache here, not built."""
    return group.session_uid in _APPENDED


def _append(path: Path, text: str, tree_type: str):
    """The group carrying the key from this file, appended; None (and nothing left behind) where the
    file is not what was written."""
    before = {g.as_pointer() for g in bpy.data.node_groups}
    try:
        with bpy.data.libraries.load(str(path), link=False) as (src, dst):
            dst.node_groups = list(src.node_groups)
    except (OSError, RuntimeError, ValueError):
        return None
    for lib in [lib for lib in bpy.data.libraries if os.path.abspath(bpy.path.abspath(lib.filepath)) == str(path)]:
        bpy.data.libraries.remove(lib)  # appended: nothing of the file still points at it
    added = [g for g in bpy.data.node_groups if g.as_pointer() not in before]
    group = next((g for g in added if g.get(KEY_PROP) == text and g.bl_idname == tree_type), None)
    if group is None or len(added) != 1:
        for g in added:
            bpy.data.node_groups.remove(g)
        return None
    stored_state.tag_own(group, "lighting")  # its name here (a name taken already gets a suffix)
    return group


def _references_other_data(group) -> bool:
    """Does the group point at any data-block (an object, an image, another group)? Appending it
    would bring a copy of that along."""
    for node in group.nodes:
        if getattr(node, "node_tree", None) is not None:
            return True
        for prop in node.bl_rna.properties:
            if prop.type == "POINTER" and isinstance(getattr(node, prop.identifier, None), bpy.types.ID):
                return True
        for socket in node.inputs:
            if isinstance(getattr(socket, "default_value", None), bpy.types.ID):
                return True
    return False


def _make_folder(where: Path) -> None:
    try:
        where.mkdir(parents=True)
    except FileExistsError:
        pass
    else:
        _prune(where)


def kept_value(name: str):
    """A JSON value kept under `name` by keep_value() for this Blender build and this code, or
    None (none kept, the cache off, or a file that does not read)."""
    where = folder()
    if where is None:
        return None
    try:
        return json.loads((where / f"{name}-{_build()}.json").read_text())
    except (OSError, ValueError):
        return None


def keep_value(name: str, value) -> None:
    """Keep a JSON value for later processes of this Blender build and this code (the sampler's
    measured offset, exact_render.calibrate); written whole or not at all, as the groups are."""
    where = folder()
    if where is None:
        return
    try:
        _make_folder(where)
        fd, tmp = tempfile.mkstemp(suffix=".json", dir=where)
        with os.fdopen(fd, "w") as f:
            json.dump(value, f)
        os.replace(tmp, where / f"{name}-{_build()}.json")
    except OSError:
        pass


def _build() -> str:
    """Blender's build (its commit): one version string can name several builds."""
    h = bpy.app.build_hash
    return (h.decode() if isinstance(h, bytes) else str(h)) or "unknown"


def _keep(group, path: Path) -> None:
    if _references_other_data(group):
        return
    try:
        _make_folder(path.parent)
        fd, tmp = tempfile.mkstemp(suffix=".blend", dir=path.parent)
        os.close(fd)
        try:
            bpy.data.libraries.write(tmp, {group}, fake_user=False, compress=True)
            os.replace(tmp, path)  # whole or not at all, for a check running beside this one
        finally:
            if os.path.exists(tmp):
                os.remove(tmp)
    except (OSError, RuntimeError):
        pass
