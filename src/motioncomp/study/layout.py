"""Where the study's stages write: one folder name per stage, and the paths of a finished run.

Stage keys are folders under the run's root: ``eval/q0`` (the held-out initial states),
``data/<spec>``, ``policies/<spec>``, ``gt/<spec>/draw<d>``, ``samples/<name>/<sampler>``,
``videos/<exp>/<name>``, ``toy2d/<sampler>-<kind>`` and ``results/<exp>``; specs are turned into
folder names by :func:`slug`. :class:`RunLayout` answers "where is X" for a run on disk, so code
outside the study (the benchmarks) can read a run without knowing these names.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from motioncomp.trajectories import TrajectorySet, load_trajectories

Q0_KEY = "eval/q0"
SET_FILE = "set.npz"
Q0_FILE = "q0.npy"
RESULT_FILE = "result.json"
RESULTS_FILE = "results.json"
RUNS_FILE = "runs.jsonl"  # a line per `reproduce` invocation: its wall time and stage counts


def slug(text: str) -> str:
    """A file-name-safe version of a spec: ``reach+x|reach+y`` -> ``reach+x_or_reach+y``."""
    for a, b in (("|", "_or_"), ("&", "_and_"), ("*", "x"), ("@", "_at"), (":", "w"), (" ", "")):
        text = text.replace(a, b)
    return re.sub(r"[^A-Za-z0-9+\-_.]", "_", text)


def dataset_key(spec: str) -> str:
    """The stage of the training demonstrations of ``spec``."""
    return f"data/{slug(spec)}"


def policy_key(spec: str) -> str:
    """The stage (a training run dir) of the policy trained on ``spec``."""
    return f"policies/{slug(spec)}"


def ground_truth_key(spec: str, draw: int) -> str:
    """The stage of ``spec``'s demonstrations at the held-out initial states, draw ``draw``."""
    return f"gt/{slug(spec)}/draw{draw}"


def samples_key(name: str, sampler: str) -> str:
    """The stage of the samples called ``name`` drawn with ``sampler``."""
    return f"samples/{slug(name)}/{sampler}"


def video_key(exp: str, name: str) -> str:
    """The stage of experiment ``exp``'s video ``name``."""
    return f"videos/{exp}/{slug(name)}"


def toy_key(sampler: str, kind: str) -> str:
    """The stage of one 2-D toy run (``kind``: analytic or learned)."""
    return f"toy2d/{sampler}-{kind}"


def result_key(exp: str) -> str:
    """The evaluation stage of experiment ``exp``."""
    return f"results/{exp}"


def load_set(ctx_or_root, key: str) -> TrajectorySet:
    """The trajectory set written by stage ``key`` (its ``set.npz``) under a stage context's root or a root path."""
    # a Path has a .root too (its anchor, "/"), so only a non-path argument is read as a context
    root = ctx_or_root if isinstance(ctx_or_root, (str, Path)) else ctx_or_root.root
    return load_trajectories(Path(root) / key / SET_FILE)


@dataclass(frozen=True)
class RunLayout:
    """The paths of a study run in ``root``: what a reader of a finished run asks for."""

    root: Path

    def policy(self, spec: str) -> Path:
        """The run dir of the policy trained on ``spec``."""
        return Path(self.root) / policy_key(spec)

    def ground_truth(self, spec: str, draw: int) -> Path:
        """The trajectory-set file of ``spec``'s ground truth at the held-out initial states."""
        return Path(self.root) / ground_truth_key(spec, draw) / SET_FILE

    def initial_states(self) -> Path:
        """The ``.npy`` file of the held-out initial states, (n, 7)."""
        return Path(self.root) / Q0_KEY / Q0_FILE

    def results(self) -> Path:
        """The run's ``results.json`` (every number in the report)."""
        return Path(self.root) / RESULTS_FILE
