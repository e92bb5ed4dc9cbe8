"""Reach demonstrations have no single-step kinks: no demo's jerk stands out from what its primitive implies."""

import numpy as np
import pytest

from motioncomp.data.generate import generate_demonstrations
from motioncomp.data.quality import reference_path
from motioncomp.data.spec import parse_spec
from motioncomp.robot.ik import IKConfig
from motioncomp.robot.jacobian import SiteJacobian

SETS = ("reach+x", "reach-x", "reach+y", "reach-y", "reach+x|reach+y", "reach+x|reach-y")
N = 150  # random initial states per set (half the sweep the kinks were first checked on, to keep the suite short)
SEED = 77  # the seed on which the kinks were reported
MEDIAN_RATIO = 5.0  # a demo's peak jerk over the median peak of its primitive's demos
DEVIATION_RATIO = 1.0  # jerk of a demo's departure from its primitive's own joint path, same scale


def peak_jerk(q: np.ndarray) -> np.ndarray:
    """Largest |Δ³q| over steps and joints of each trajectory in ``q`` (..., L+1, dof): (...)."""
    return np.abs(np.diff(q, 3, axis=-2)).max(axis=(-2, -1))


@pytest.mark.slow
@pytest.mark.parametrize("name", SETS)
def test_no_reach_demo_has_a_kink(name):
    ts = generate_demonstrations(name, N, seed=SEED, progress=False)
    spec, jac = parse_spec(name), SiteJacobian()
    peak = peak_jerk(ts.q)
    # a mixture's parts have different typical jerks (reach+x's median is ~3x reach+y's), so each
    # demo is compared with the demos of its own primitive, not with the whole mixture's median
    scale = np.empty(len(ts))
    for label in np.unique(ts.label):
        part = ts.label == label
        scale[part] = np.median(peak[part])
        worst = (peak[part] / scale[part]).max()
        assert worst <= MEDIAN_RATIO, f"{spec.names[label]}: a demo's peak jerk is {worst:.1f}x the median"
    # what the IK adds to the primitive's own joint path (quality.reference_path) must be smooth
    # wherever the IK is undamped; inside the singularity band the damping departs from it by design
    s = np.arange(ts.q.shape[1]) / (ts.q.shape[1] - 1)
    checked = 0
    for i in range(len(ts)):
        if jac.terms(ts.q[i]).sigma.min() < IKConfig().singular_threshold:
            continue
        own = reference_path(ts.q[i, 0], ts.ee[i, 0] + spec.displacement(s, ts.label[i], ts.params[i]), jac)
        deviation = peak_jerk(ts.q[i] - own) / scale[i]
        assert deviation <= DEVIATION_RATIO, f"demo {i} departs from its primitive's path with a kink ({deviation:.2f}x)"
        checked += 1
    assert checked >= 0.95 * N
