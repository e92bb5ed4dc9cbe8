"""The sampler registry: name -> the module and function that run it and the keyword options it accepts.

Kept free of torch imports so the CLI can list the samplers cheaply; :func:`Sampler.function`
imports the sampler's module on first use. Adding a sampler is one module with a function
``run(denoiser, x_T, *, obs, generator, steps, progress, precision, **options) -> x0`` plus one
:data:`SAMPLERS` line.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Callable

from motioncomp.runtime.errors import MotioncompError


@dataclass(frozen=True)
class Sampler:
    """A registered sampler: ``module.function`` runs it; ``options`` are the keyword options it takes beyond
    ``steps``; ``settings`` (optional) names ``module.settings(T, **options) -> dict``, those options checked and
    with defaults, as recorded in metadata; ``records_stats``: the function takes ``stats: dict`` and fills it
    (ε-evaluations per sample, acceptance rates, ESS traces)."""

    module: str
    function_name: str
    options: tuple[str, ...] = ()
    settings: str | None = None
    records_stats: bool = False

    def function(self) -> Callable:
        """The sampler's function (imports its module)."""
        return getattr(importlib.import_module(self.module), self.function_name)

    def settings_of(self, T: int, **options) -> dict | None:
        """The checked options with defaults filled in, or None when the sampler records none."""
        if self.settings is None:
            return None
        return getattr(importlib.import_module(self.module), self.settings)(T, **options)


SAMPLERS: dict[str, Sampler] = {
    "ddpm": Sampler("motioncomp.sampling.ddpm", "ddpm"),
    "ddim": Sampler("motioncomp.sampling.ddim", "ddim", options=("eta",)),
    "ula": Sampler("motioncomp.sampling.ula", "ula", options=("mcmc_steps", "step_scale", "levels", "max_step",
                                                                "stable"), settings="ula_settings"),
    "uhmc": Sampler("motioncomp.sampling.uhmc", "uhmc", options=("mcmc_steps", "leapfrog", "step_scale", "damping",
                                                                  "levels"), settings="uhmc_settings",
                    records_stats=True),
    "smc": Sampler("motioncomp.sampling.smc", "smc", options=("particles", "ess_threshold", "moves", "move_every",
                                                               "mcmc_steps", "leapfrog", "step_scale", "damping",
                                                               "levels"), settings="settings", records_stats=True),
    "mala": Sampler("motioncomp.sampling.metropolis", "mala", options=("mcmc_steps", "step_scale", "levels",
                                                                        "cap_scale"), settings="mala_settings", records_stats=True),
    "hmc": Sampler("motioncomp.sampling.metropolis", "hmc", options=("mcmc_steps", "leapfrog", "step_scale", "damping",
                                                                      "levels", "cap_scale"), settings="hmc_settings",
                   records_stats=True),
}

# What `motioncomp compose --sampler` takes: every sampler plus the joint-space baseline (sampling/baselines.py).
COMPOSE_CHOICES = (*SAMPLERS, "interpolate-config")


def get_sampler(name: str) -> Sampler:
    """The registered sampler ``name``; a one-line error lists the valid names."""
    try:
        return SAMPLERS[name]
    except KeyError:
        raise MotioncompError(f"unknown sampler '{name}' (valid: {', '.join(SAMPLERS)})") from None


def check_options(name: str, options: dict) -> Sampler:
    """The sampler ``name``, after checking that it accepts every key of ``options``; one-line errors."""
    entry = get_sampler(name)
    bad = [k for k in options if k not in entry.options]
    if bad:
        owners = [s for s, e in SAMPLERS.items() if all(k in e.options for k in bad)]
        where = (f"the {owners[0]} sampler only" if len(owners) == 1 else
                 f"the {', '.join(owners)} samplers" if owners else "other samplers")
        raise MotioncompError(f"{', '.join(bad)} {'applies' if len(bad) == 1 else 'apply'} to {where}, not '{name}'")
    return entry
