"""The 3-D view: the FR3's visual meshes from its MjModel posed by ``mj_kinematics``, and end-effector paths.

Each body's visual mesh geoms (group 2) are merged per colour into one mesh in the body frame,
under a viser frame per body; :meth:`RobotView.set_q` moves only those frames.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import mujoco
import numpy as np

VISUAL_GROUP = 2
CELL = 0.004  # m: vertex-clustering cell of the drawn meshes (the menagerie's visual meshes have ~230k triangles)
COMPOSED_COLOR = (230, 110, 0)
SELECTED_COLOR = (20, 20, 20)
PARENT_COLORS = ((31, 119, 180), (44, 160, 44), (148, 103, 189), (214, 39, 40), (140, 86, 75), (23, 190, 207))
FADE = 0.65  # parents' colours are mixed this much towards white


@dataclass
class BodyMesh:
    """One colour's merged visual mesh of one body, in that body's frame."""

    body: int
    vertices: np.ndarray  # (V, 3) float32
    faces: np.ndarray  # (F, 3) uint32
    color: tuple[int, int, int]


def _geom_color(model: mujoco.MjModel, g: int) -> tuple[int, int, int]:
    mat = int(model.geom_matid[g])
    rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
    return tuple(int(round(255 * c)) for c in rgba[:3])


def cluster_vertices(vertices: np.ndarray, faces: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertex-clustering simplification: vertices in one ``cell``-sized cube merge into their mean.

    Faces whose corners merge are dropped, as are repeated faces. With ``cell`` <= 0 the mesh is returned as is.
    """
    if cell <= 0:
        return vertices, faces
    _, inverse = np.unique(np.floor(vertices / cell).astype(np.int64), axis=0, return_inverse=True)
    inverse = inverse.reshape(-1)
    counts = np.bincount(inverse)
    merged = np.stack([np.bincount(inverse, vertices[:, k]) / counts for k in range(3)], axis=1)
    f = inverse[faces]
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
    _, keep = np.unique(np.sort(f, axis=1), axis=0, return_index=True)
    return merged.astype(vertices.dtype), f[np.sort(keep)]


def body_meshes(model: mujoco.MjModel, group: int = VISUAL_GROUP, cell: float = CELL) -> list[BodyMesh]:
    """The model's mesh geoms of ``group`` in their bodies' frames, merged per (body, colour), clustered at ``cell`` m."""
    parts: dict[tuple[int, tuple], list[tuple[np.ndarray, np.ndarray]]] = defaultdict(list)
    for g in range(model.ngeom):
        if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH or model.geom_group[g] != group:
            continue
        mid = int(model.geom_dataid[g])
        va, vn = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
        fa, fn = int(model.mesh_faceadr[mid]), int(model.mesh_facenum[mid])
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        verts = model.mesh_vert[va:va + vn] @ rot.reshape(3, 3).T + model.geom_pos[g]
        parts[(int(model.geom_bodyid[g]), _geom_color(model, g))].append((verts, model.mesh_face[fa:fa + fn]))
    meshes = []
    for (body, color), pieces in parts.items():
        offsets = np.cumsum([0] + [len(v) for v, _ in pieces[:-1]])
        verts = np.concatenate([v for v, _ in pieces]).astype(np.float32)
        faces = np.concatenate([f + o for (_, f), o in zip(pieces, offsets)]).astype(np.uint32)
        meshes.append(BodyMesh(body, *cluster_vertices(verts, faces, cell), color))
    return meshes


class RobotView:
    """The arm in a viser scene: one frame per body holding its meshes; ``set_q`` poses it."""

    def __init__(self, server, model: mujoco.MjModel, root: str = "/fr3"):
        self.server = server
        self.model = model
        self.data = mujoco.MjData(model)
        meshes = body_meshes(model)
        self.frames = {b: server.scene.add_frame(f"{root}/body{b}", show_axes=False)
                       for b in sorted({m.body for m in meshes})}
        for i, m in enumerate(meshes):
            server.scene.add_mesh_simple(f"{root}/body{m.body}/mesh{i}", m.vertices, m.faces, color=m.color,
                                         cast_shadow=False, receive_shadow=False)

    def poses(self, q: np.ndarray) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """World (position, wxyz quaternion) of each drawn body at joint vector ``q`` (7,)."""
        self.data.qpos[: len(q)] = q
        mujoco.mj_kinematics(self.model, self.data)
        return {b: (self.data.xpos[b].copy(), self.data.xquat[b].copy()) for b in self.frames}

    def set_q(self, q: np.ndarray) -> None:
        """Move the arm to joint vector ``q`` (7,) in one atomic scene update."""
        poses = self.poses(q)
        with self.server.atomic():
            for b, (pos, quat) in poses.items():
                self.frames[b].position = pos
                self.frames[b].wxyz = quat


def path_segments(ee: np.ndarray) -> np.ndarray:
    """Paths (n, L+1, 3) as line segments (n·L, 2, 3): consecutive points of each path."""
    ee = np.asarray(ee, dtype=np.float32)
    return np.stack([ee[:, :-1], ee[:, 1:]], axis=2).reshape(-1, 2, 3)


def faded(color: tuple[int, int, int], amount: float = FADE) -> tuple[int, int, int]:
    """``color`` mixed ``amount`` of the way towards white."""
    return tuple(int(round(c + (255 - c) * amount)) for c in color)


def draw_paths(server, composed_ee: np.ndarray, parents_ee: list[np.ndarray], selected: int) -> None:
    """All composed paths, the selected one thicker, and each parent's paths faded, replacing earlier ones."""
    with server.atomic():
        for i, ee in enumerate(parents_ee):
            server.scene.add_line_segments(f"/paths/parent{i}", path_segments(ee),
                                           faded(PARENT_COLORS[i % len(PARENT_COLORS)]), thickness=0.0035)
        server.scene.add_line_segments("/paths/composed", path_segments(composed_ee), COMPOSED_COLOR,
                                       thickness=0.005)
        sel = composed_ee[min(max(selected, 0), len(composed_ee) - 1)][None]
        server.scene.add_line_segments("/paths/selected", path_segments(sel), SELECTED_COLOR, thickness=0.007)
