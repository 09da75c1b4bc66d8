"""Render and colour-management settings as they were before Set Up Exact Render, kept on the
scene as one ID property group, so that they survive save, reopen and undo like any other scene
data, and Restore Previous Render Settings can put every one of them back.

    scene["GL_Lighting_previous_render"] = {
        "values": {"render.engine": "BLENDER_EEVEE", "view_settings.view_transform": "AgX", ...},
        "labels": {"render.engine": "Render Engine", ...},
        "world": <the World it had, absent for none>, "world_fake_user": False}

The key does not start with "gl_": it is no GL state. A second setup adds only settings not
stored yet, so what comes back is always the user's own, from before the first setup.
"""
from __future__ import annotations

from dataclasses import dataclass

from .colour_management import KEEP, OUTPUT, OVERRIDE_SETTINGS, differs, get, resolve

KEY = "GL_Lighting_previous_render"


@dataclass(frozen=True)
class Change:
    path: str  # from the scene, e.g. "view_settings.view_transform"
    label: str
    before: object
    after: object

    def text(self, scene=None) -> str:
        return f"{self.label}: {describe(scene, self.path, self.before)} → {describe(scene, self.path, self.after)}"


def shown(value) -> str:
    if isinstance(value, bool):
        return "On" if value else "Off"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def describe(scene, path: str, value) -> str:
    """A value as the UI names it: an enum item's name where Blender lists it (Blackman-Harris,
    OpenEXR), else the value itself."""
    found = resolve(scene, path) if scene is not None and isinstance(value, str) else None
    if found is not None:
        prop = found[0].bl_rna.properties[found[1]]
        if prop.type == "ENUM":
            item = prop.enum_items.get(value)
            if item is not None:
                return item.name
    return shown(value)


def _plain(value):
    return value.to_list() if hasattr(value, "to_list") else value


def _overriding(scene) -> bool:
    """Does the output override its colour management, now or in the kept settings? Only then
    do its own settings matter; reading them otherwise can log Blender warnings (an unset
    linear colour space "matches no enum")."""
    group = scene.get(KEY)
    kept = _plain(group["values"].get(OUTPUT[0])) if group is not None else None
    return "OVERRIDE" in (get(scene, OUTPUT[0]), kept)


def apply(scene, settings) -> list[Change]:
    """Set each (path, value, label) in order where it differs (a value KEEP is only watched);
    paths this Blender lacks are skipped. Returns what changed, with the value it had before any
    was set: one setting can change another (Raw resets the look to None), and that one's old
    value must be kept too."""
    settings = [s for s in settings if s[1] is not KEEP or _overriding(scene)]
    found = [(path, value, label, resolve(scene, path)) for path, value, label in settings]
    found = [(path, value, label, owner) for path, value, label, owner in found if owner is not None]
    before = {path: _plain(getattr(*owner)) for path, _, _, owner in found}
    for _path, value, _label, owner in found:
        if value is not KEEP and differs(getattr(*owner), value):
            setattr(*owner, value)
    return [Change(path, label, before[path], _plain(getattr(*owner))) for path, _, label, owner in found
            if differs(before[path], _plain(getattr(*owner)))]


def remember(scene, changes, world_changed_from=None, world_changed: bool = False) -> None:
    """Add the values `changes` replaced to the scene's backup (the ones already there stay)."""
    if not changes and not world_changed:
        return
    group = scene.get(KEY)
    if group is None:
        scene[KEY] = {"values": {}, "labels": {}}
        group = scene[KEY]
    values, labels = group["values"], group["labels"]
    for c in changes:
        if c.path not in values:
            values[c.path] = c.before
            labels[c.path] = c.label
    if world_changed and "world_fake_user" not in group:
        if world_changed_from is not None:
            group["world"] = world_changed_from
        group["world_fake_user"] = bool(world_changed_from.use_fake_user) if world_changed_from else False


def has_backup(scene) -> bool:
    return scene.get(KEY) is not None


def stored(scene) -> list[tuple[str, str, object, object]]:
    """(path, label, stored value, current value) of every setting the backup holds."""
    group = scene.get(KEY)
    if group is None:
        return []
    out = []
    for path, value in group["values"].items():
        found = resolve(scene, path)
        out.append((path, group["labels"].get(path, path), _plain(value), getattr(*found) if found else None))
    if "world_fake_user" in group:
        old = group.get("world")
        out.append(("world", "World", old.name if old is not None else "None",
                    scene.world.name if scene.world else "None"))
    return out


def restore(scene) -> tuple[list[Change], list[str]]:
    """Put every stored value back, in the order it was stored, and drop the backup. Returns
    what changed and the values this Blender refused (named, with the reason)."""
    group = scene.get(KEY)
    if group is None:
        return [], []
    changes, refused = [], []
    # what no setup changed stays as it is now, even where restoring another setting resets it
    overriding = _overriding(scene)
    untouched = [(path, resolve(scene, path)) for path, _, _ in OVERRIDE_SETTINGS
                 if overriding and path not in group["values"]]
    untouched = [(owner, _plain(getattr(*owner))) for _, owner in untouched if owner is not None]
    for path, value in group["values"].items():
        found = resolve(scene, path)
        value = _plain(value)
        if found is None:
            refused.append(f"{path} = {value!r}: this Blender has no such setting")
            continue
        before = getattr(*found)
        try:
            setattr(*found, value)
        except (TypeError, ValueError) as e:
            refused.append(f"{path} = {value!r}: {e}")
            continue
        if differs(before, value):
            changes.append(Change(path, group["labels"].get(path, path), before, getattr(*found)))
    for owner, value in untouched:
        if differs(_plain(getattr(*owner)), value):
            setattr(*owner, value)
    if "world_fake_user" in group:
        old = group.get("world")
        if scene.world != old:
            changes.append(Change("world", "World", scene.world.name if scene.world else "None",
                                  old.name if old else "None"))
        scene.world = old
        if old is not None:
            old.use_fake_user = bool(group["world_fake_user"])
    del scene[KEY]
    return changes, refused
