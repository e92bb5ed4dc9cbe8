"""The code each kind of study stage runs, hashed into its config so a code change reruns it."""

from __future__ import annotations

from motioncomp.study.cache import code_hash

# What each kind of stage runs. Upstream code is covered by the dependency chain (a policy's hash
# includes its dataset's), so each entry lists only the code of its own step.
CODE: dict[str, tuple[str, ...]] = {
    "data": ("motioncomp.robot", "motioncomp.data", "motioncomp.trajectories"),
    "train": ("motioncomp.model", "motioncomp.diffusion", "motioncomp.data.split", "motioncomp.runtime.device"),
    "sample": ("motioncomp.sampling", "motioncomp.diffusion", "motioncomp.model", "motioncomp.commands.workflows",
               "motioncomp.trajectories"),
    "toy2d": ("motioncomp.toy", "motioncomp.sampling"),
    "video": ("motioncomp.viz.video", "motioncomp.viz.framing", "motioncomp.robot"),
    "physics": ("motioncomp.execution", "motioncomp.viz", "motioncomp.robot"),
}


def stage_code(kind: str) -> str:
    """:func:`~motioncomp.study.cache.code_hash` of the code a stage of ``kind`` (a key of :data:`CODE`) runs."""
    return code_hash(*CODE[kind])
