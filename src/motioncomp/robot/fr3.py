"""The Franka Research 3 model from MuJoCo Menagerie, and its fixed names.

The model is never copied into this project: ``mujoco_menagerie`` finds it, downloading it once
when online, or under ``MENAGERIE_ROOT`` offline (``MENAGERIE_ROOT=../shared/menagerie``).

Compiling the XML (its meshes, their convex hulls) takes about a second, so :func:`load_fr3` keeps the
compiled model as a MuJoCo binary (``.mjb``, the same model bit for bit) in :func:`cache_dir`, keyed on
the MuJoCo version, the entry and the bytes of every file the entry reads; later processes load that
in a fraction of the time. ``MOTIONCOMP_CACHE_DIR=off`` compiles every time.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

import mujoco
import numpy as np

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_bytes

ROBOT_NAME = "franka_fr3"
MODEL_ENTRY = "fr3"  # the bare arm, for kinematics and IK
SCENE_ENTRY = "scene"  # arm plus floor and lights, for rendering
EE_SITE = "attachment_site"
HOME_KEY = "home"
DOF = 7


def _load(entry: str, what: str = "model"):
    import mujoco_menagerie

    try:
        robot = mujoco_menagerie.get(ROBOT_NAME)
        if what == "files":  # the paths the entry reads (its XML, includes and meshes)
            return robot.files(entry)
        return robot.spec(entry) if what == "spec" else robot.model(entry)
    except Exception as e:  # MenagerieError, DownloadError, network errors, ...
        root = os.environ.get("MENAGERIE_ROOT")
        where = f"MENAGERIE_ROOT={root}" if root else "MENAGERIE_ROOT is unset"
        raise MotioncompError(
            f"cannot load the FR3 model '{ROBOT_NAME}' ({where}): set MENAGERIE_ROOT to a folder "
            f"holding {ROBOT_NAME}/ (e.g. MENAGERIE_ROOT=../shared/menagerie) [{type(e).__name__}: {e}]"
        ) from None


def cache_dir() -> Path | None:
    """Where compiled models are kept: ``MOTIONCOMP_CACHE_DIR``, else ``$XDG_CACHE_HOME/motioncomp`` or
    ``~/.cache/motioncomp``; None when ``MOTIONCOMP_CACHE_DIR`` is ``off``."""
    named = os.environ.get("MOTIONCOMP_CACHE_DIR")
    if named == "off":
        return None
    if named:
        return Path(named)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "motioncomp"


def _compiled_path(entry: str) -> Path | None:
    """The cache file of ``entry``'s compiled model (None without a cache, or when a source cannot be read)."""
    root = cache_dir()
    if root is None:
        return None
    digest = hashlib.sha256(f"{mujoco.__version__}\0{entry}".encode())
    try:
        for name in sorted(str(f) for f in _load(entry, "files")):
            digest.update(f"\0{os.path.basename(name)}\0".encode())
            digest.update(Path(name).read_bytes())
    except OSError:
        return None
    return root / f"{ROBOT_NAME}-{entry}-{digest.hexdigest()[:20]}.mjb"


def _model(entry: str) -> mujoco.MjModel:
    """``entry`` compiled, through the binary cache when there is one (a cache that cannot be written is skipped)."""
    path = _compiled_path(entry)
    if path is not None and path.is_file():
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(lambda message: None)  # a damaged file: no MUJOCO_LOG.TXT in the caller's folder
        try:
            return mujoco.MjModel.from_binary_path(str(path))
        except Exception:  # a damaged cache file: compile and replace it
            pass
        finally:
            mujoco.set_mju_user_warning(previous)
    model = _load(entry)
    if path is not None:
        buffer = np.empty(mujoco.mj_sizeModel(model), dtype=np.uint8)
        mujoco.mj_saveModel(model, None, buffer)
        try:
            atomic_write_bytes(path, buffer.tobytes())
            for old in path.parent.glob(f"{ROBOT_NAME}-{entry}-*.mjb"):  # other versions' or sources' compilations
                if old != path:
                    old.unlink(missing_ok=True)
        except OSError:  # a read-only or full cache: the compiled model is as good
            pass
    return model


@functools.lru_cache(maxsize=None)
def load_fr3(entry: str = MODEL_ENTRY) -> mujoco.MjModel:
    """The FR3 ``MjModel`` (cached; treat as read-only). ``entry`` is ``"fr3"`` or ``"scene"``."""
    return _model(entry)


def fr3_spec(entry: str = SCENE_ENTRY) -> mujoco.MjSpec:
    """A fresh, editable ``MjSpec`` of the FR3 (``"scene"``: arm plus floor and lights; ``"fr3"``: the bare arm)."""
    return _load(entry, "spec")


def home_qpos() -> np.ndarray:
    """The ``home`` keyframe's joint positions, (7,)."""
    model = load_fr3()
    return model.key(HOME_KEY).qpos[:DOF].copy()


def joint_limits() -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper joint limits, each (7,), in radians."""
    model = load_fr3()
    rng = model.jnt_range[:DOF]
    return rng[:, 0].copy(), rng[:, 1].copy()
