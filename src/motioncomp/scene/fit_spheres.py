"""Fit the arm's collision spheres to the menagerie FR3's collision meshes and store them in the package.

Per link, the mesh vertices (in the body frame) and a 1 cm grid of points inside their convex hull (MuJoCo
collides with the hull) are split into ``k`` clusters by k-means (fixed seed);
each sphere is centred on its cluster's bounding-box centre, grown to its farthest vertex, and the
assignment is repeated (each vertex to the sphere it needs the least growth of) until it stops changing.
Every such point is inside a sphere by construction; :func:`mesh_volume` and the measured cover factor:
docs/constraints.md. Run ``python -m motioncomp.scene.fit_spheres`` to refit (it rewrites
``scene/data/fr3_spheres.json``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import mujoco
import numpy as np

from motioncomp.robot.fr3 import load_fr3
from motioncomp.runtime.files import atomic_write_json

DATA = Path(__file__).with_name("data") / "fr3_spheres.json"
# Spheres per link: more on the long links; link0 is the fixed base (kept for the table and self checks).
COUNTS = {"fr3_link0": 3, "fr3_link1": 4, "fr3_link2": 4, "fr3_link3": 4, "fr3_link4": 4, "fr3_link5": 4,
          "fr3_link6": 3, "fr3_link7": 3}
ITERATIONS = 30
GRID_M = 0.01  # spacing of the interior points that the spheres must cover too


def collision_meshes(model: mujoco.MjModel) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Body name -> (vertices (V, 3) in the body frame, faces (F, 3)) of each collision-mesh geom (group 3)."""
    out = {}
    for g in range(model.ngeom):
        if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH or model.geom_group[g] != 3:
            continue
        m = int(model.geom_dataid[g])
        v0, nv = int(model.mesh_vertadr[m]), int(model.mesh_vertnum[m])
        f0, nf = int(model.mesh_faceadr[m]), int(model.mesh_facenum[m])
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        verts = model.geom_pos[g] + model.mesh_vert[v0:v0 + nv].astype(np.float64) @ rot.reshape(3, 3).T
        out[model.body(int(model.geom_bodyid[g])).name] = (verts, model.mesh_face[f0:f0 + nf].copy())
    return out


def mesh_volume(verts: np.ndarray, faces: np.ndarray) -> float:
    """Enclosed volume of a closed triangle mesh (divergence theorem; orientation-independent)."""
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    return abs(float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6.0)


def hull_points(verts: np.ndarray, spacing: float = GRID_M) -> np.ndarray:
    """The vertices plus the points of a ``spacing`` grid inside their convex hull (what MuJoCo collides with)."""
    from scipy.spatial import Delaunay  # here, not at the top: scene.arm reads DATA on every command's path

    lo, hi = verts.min(0), verts.max(0)
    axes = [np.arange(a + spacing / 2, b, spacing) for a, b in zip(lo, hi)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    inside = Delaunay(verts).find_simplex(grid) >= 0
    return np.concatenate([verts, grid[inside]])


def fit_link(verts: np.ndarray, k: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``k`` spheres (centres (k, 3), radii (k,)) that contain every vertex (see the module docstring)."""
    from scipy.cluster.vq import kmeans2

    _, label = kmeans2(verts, k, minit="++", seed=np.random.default_rng(seed))
    centres, radii = np.zeros((k, 3)), np.zeros(k)
    for _ in range(ITERATIONS):
        for j in range(k):
            pts = verts[label == j]
            if len(pts) == 0:
                centres[j], radii[j] = verts.mean(0), 0.0
                continue
            centres[j] = 0.5 * (pts.min(0) + pts.max(0))
            radii[j] = np.linalg.norm(pts - centres[j], axis=1).max()
        dist = np.linalg.norm(verts[:, None] - centres[None], axis=-1)
        new = np.argmin(np.maximum(dist - radii[None], 0.0) + 1e-6 * dist, axis=1)
        if np.array_equal(new, label):
            break
        label = new
    keep = radii > 0
    return centres[keep], radii[keep]


def union_volume(centres: np.ndarray, radii: np.ndarray, spacing: float = 0.002) -> float:
    """Volume of the union of spheres, counted on a ``spacing`` grid (overlaps once)."""
    lo, hi = (centres - radii[:, None]).min(0), (centres + radii[:, None]).max(0)
    axes = [np.arange(a + spacing / 2, b, spacing) for a, b in zip(lo, hi)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    inside = np.zeros(len(grid), dtype=bool)
    for c, r in zip(centres, radii):
        inside |= np.einsum("ij,ij->i", grid - c, grid - c) <= r * r
    return float(inside.sum()) * spacing ** 3


def fit(model: mujoco.MjModel | None = None) -> dict:
    """The sphere model: ``{"spheres": [{"body", "center", "radius"}], "volume": {...}}`` fitted to ``model``."""
    model = load_fr3() if model is None else model
    spheres, sphere_vol, union_vol, mesh_vol = [], 0.0, 0.0, 0.0
    for body, (verts, faces) in collision_meshes(model).items():
        centres, radii = fit_link(hull_points(verts), COUNTS.get(body, 4))
        spheres += [{"body": body, "center": [round(float(v), 6) for v in c], "radius": round(float(r) + 1e-6, 6)}
                    for c, r in zip(centres, radii)]
        sphere_vol += float(np.sum(4.0 / 3.0 * np.pi * radii ** 3))
        union_vol += union_volume(centres, radii)
        mesh_vol += mesh_volume(verts, faces)
    return {"source": "menagerie franka_fr3 collision meshes (fr3_link*_collision)", "spheres": spheres,
            "volume": {"spheres_sum_m3": sphere_vol, "spheres_union_m3": union_vol, "meshes_m3": mesh_vol,
                       "sum_factor": sphere_vol / mesh_vol, "union_factor": union_vol / mesh_vol}}


def main(argv: list[str] | None = None) -> int:
    """Refit and rewrite the package's sphere file; print the count and the volume factor."""
    out = fit()
    atomic_write_json(DATA, out)
    v = out["volume"]
    print(f"{len(out['spheres'])} spheres, volume {v['sum_factor']:.2f}x (sum) / {v['union_factor']:.2f}x (union) "
          f"the meshes' -> {DATA}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
