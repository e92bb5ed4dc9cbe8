"""Every sampler's output on a fixed seed equals what it gave when tests/data/sampler_reference.npz was recorded.

The cases (tests/sampler_cases.py) run each registered sampler, with default and non-default options, on an
analytic energy product whose weights sum to 1.5; the file was written by ``python tests/sampler_cases.py
tests/data/sampler_reference.npz``. A change to a sampler's arithmetic or noise order shows here.
"""

from pathlib import Path

import numpy as np
import pytest
from sampler_cases import ANALYTIC, energy_product, run_case, stat_floats

from motioncomp.sampling.registry import SAMPLERS

REFERENCE = Path(__file__).parent / "data" / "sampler_reference.npz"


def test_every_sampler_has_a_case():
    assert {s for s, _, _ in ANALYTIC.values()} == set(SAMPLERS)


@pytest.mark.parametrize("name", list(ANALYTIC))
def test_sampler_output_equals_the_recorded_one(name):
    sampler, steps, options = ANALYTIC[name]
    x, stats = run_case(energy_product(), sampler, steps, options)
    with np.load(REFERENCE) as ref:
        expected, expected_stats = ref[name], ref[f"{name}/stats"]
    # Recorded on an AMD EPYC; another CPU sums float32 in another order: on an Intel Xeon ddim and smc differ by
    # up to 2.3e-5 at values near 80 (2.8e-7 relative, about 2 float32 ulps), so the bound is relative as well
    # (8 ulps) as absolute (same machine: bit-equal).
    assert x.shape == expected.shape
    np.testing.assert_allclose(x.numpy(), expected, rtol=1e-6, atol=1e-5)
    # the statistics (ESS traces, acceptance) are float64 functions of those float32 values: up to 8.3e-7 relative
    # on the Xeon, so 1e-5 relative
    np.testing.assert_allclose(stat_floats(stats), expected_stats, rtol=1e-5, atol=1e-9)
