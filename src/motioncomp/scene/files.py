"""The scene file: JSON, versioned, read and written with one-line errors (the format: docs/scenes.md).

    {"format": "motioncomp-scene", "version": 1,
     "obstacles": [{"type": "sphere", "center": [x, y, z], "radius": r},
                   {"type": "box", "center": [...], "half_extents": [...], "quat": [w, x, y, z]},
                   {"type": "capsule", "start": [...], "end": [...], "radius": r}],
     "table": {"height": z}}

Every obstacle may carry a ``name``; ``quat`` is optional (identity); ``table`` may be absent or null.
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import MIB, atomic_write_json, parse_json, read_text_limited
from motioncomp.scene.shapes import SHAPES, Obstacle, Scene, number

FORMAT = "motioncomp-scene"
VERSION = 1
TOP_KEYS = ("format", "version", "obstacles", "table")
SCENE_LIMIT = 16 * MIB  # bytes: 500 obstacles take about 60 kB


def _keys(cls) -> tuple[str, ...]:
    return tuple(f.name for f in fields(cls))


def obstacle_from_dict(d: dict, where: str) -> Obstacle:
    """One obstacle from its dict (``type`` plus the shape's fields), or a one-line error naming ``where``."""
    if not isinstance(d, dict):
        raise MotioncompError(f"{where} must be an object, got {type(d).__name__}")
    kind = d.get("type")
    if kind not in SHAPES:
        raise MotioncompError(f"{where}: unknown obstacle type {kind!r} (valid: {', '.join(SHAPES)})")
    cls = SHAPES[kind]
    valid = _keys(cls)
    extra = [k for k in d if k != "type" and k not in valid]
    if extra:
        raise MotioncompError(f"{where}: unknown key(s) {', '.join(map(repr, extra))} for a {kind} "
                              f"(valid: type, {', '.join(valid)})")
    missing = [k for k in valid if k not in ("name", "quat") and k not in d]
    if missing:
        raise MotioncompError(f"{where}: a {kind} needs {', '.join(missing)}")
    args = {k: v for k, v in d.items() if k != "type"}
    if "name" in args and not isinstance(args["name"], str):
        raise MotioncompError(f"{where}: name must be a string, got {args['name']!r}")
    try:
        return cls(**args)
    except MotioncompError as e:
        raise MotioncompError(f"{where}: {e}") from None


def scene_from_dict(d: dict, where: str = "scene") -> Scene:
    """A :class:`Scene` from the file's dict (see the module docstring), with one-line errors."""
    if not isinstance(d, dict):
        raise MotioncompError(f"{where} must be a JSON object")
    extra = [k for k in d if k not in TOP_KEYS]
    if extra:
        raise MotioncompError(f"{where}: unknown key(s) {', '.join(map(repr, extra))} (valid: {', '.join(TOP_KEYS)})")
    if d.get("format") != FORMAT:
        raise MotioncompError(f"{where}: 'format' must be {FORMAT!r}, got {d.get('format')!r}")
    if type(d.get("version")) is not int or d["version"] != VERSION:  # true == 1 in Python
        raise MotioncompError(f"{where}: unsupported scene version {d.get('version')!r} (this motioncomp reads {VERSION})")
    obstacles = d.get("obstacles", [])
    if not isinstance(obstacles, list):
        raise MotioncompError(f"{where}: 'obstacles' must be a list")
    obs = tuple(obstacle_from_dict(o, f"{where}: obstacle {i}") for i, o in enumerate(obstacles))
    table = d.get("table")
    if table is not None:
        if not isinstance(table, dict) or set(table) != {"height"}:
            raise MotioncompError(f"{where}: 'table' must be {{\"height\": z}} or null, got {table!r}")
        table = number(table["height"], f"{where}: table height")
    try:
        return Scene(obs, table)
    except MotioncompError as e:
        raise MotioncompError(f"{where}: {e}") from None


def obstacle_to_dict(o: Obstacle) -> dict:
    """The file's dict of one obstacle (lists for vectors; no name when it has none)."""
    out = {"type": o.kind}
    for k in _keys(type(o)):
        v = getattr(o, k)
        if k == "name" and not v:
            continue
        out[k] = list(v) if isinstance(v, tuple) else v
    return out


def scene_to_dict(scene: Scene) -> dict:
    """The file's dict of ``scene`` (the inverse of :func:`scene_from_dict`)."""
    return {"format": FORMAT, "version": VERSION, "obstacles": [obstacle_to_dict(o) for o in scene.obstacles],
            "table": None if scene.table is None else {"height": scene.table}}


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file (one-line errors for a missing file, bad JSON, bad content)."""
    path = Path(path)
    d = parse_json(read_text_limited(path, SCENE_LIMIT, "scene file"), f"scene file {path} is not valid JSON")
    return scene_from_dict(d, f"scene file {path}")


def save_scene(path: str | Path, scene: Scene) -> None:
    """Write ``scene`` to ``path`` atomically."""
    atomic_write_json(Path(path), scene_to_dict(scene))
