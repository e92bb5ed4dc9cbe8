"""The sampler registry: name -> the module and function that run it and the dataclass of its options.

Kept free of torch imports so the CLI can list the samplers and check their options cheaply:
the option dataclasses live in the torch-free :mod:`motioncomp.sampling.options` and
:func:`Sampler.function` imports the sampler's module on first use. Adding a sampler is one module
with a function ``run(denoiser, x_T, *, obs, generator, steps, progress, precision, **options) -> x0``
whose ``options`` are the fields of its dataclass, that dataclass, and one :data:`SAMPLERS` line.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, fields, make_dataclass

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.options import (DdimOptions, DdpmOptions, HmcOptions, MalaOptions, SamplerOptions, SmcOptions,
                                         UhmcOptions, UlaOptions)


@dataclass(frozen=True)
class Sampler:
    """A registered sampler: ``module.function`` runs it; ``options`` is the dataclass of the keyword options it
    takes beyond ``steps``; ``records_stats``: the function takes ``stats: dict`` and fills it (ε-evaluations per
    sample, acceptance rates, ESS traces); ``needs_energy``: every expert must have an energy; ``pins``: it can
    hold an end pin."""

    module: str
    function_name: str
    options: type[SamplerOptions] = DdpmOptions
    records_stats: bool = False
    needs_energy: bool = False
    pins: bool = True  # can hold an end pin (motioncomp.sampling.pin)

    def function(self) -> Callable:
        """The sampler's function (imports its module)."""
        return getattr(importlib.import_module(self.module), self.function_name)

    def option_names(self) -> tuple[str, ...]:
        """The names of the options the sampler takes."""
        return tuple(f.name for f in fields(self.options))

    def resolve(self, T: int, options: Mapping) -> SamplerOptions:
        """``options`` checked and with every default filled in (levels for a schedule of T levels)."""
        return self.options.of(options).resolve(T)


SAMPLERS: dict[str, Sampler] = {
    "ddpm": Sampler("motioncomp.sampling.ddpm", "ddpm", DdpmOptions),
    "ddim": Sampler("motioncomp.sampling.ddim", "ddim", DdimOptions),
    "ula": Sampler("motioncomp.sampling.ula", "ula", UlaOptions),
    "uhmc": Sampler("motioncomp.sampling.uhmc", "uhmc", UhmcOptions, records_stats=True),
    "smc": Sampler("motioncomp.sampling.smc", "smc", SmcOptions, records_stats=True),
    "mala": Sampler("motioncomp.sampling.metropolis", "mala", MalaOptions, records_stats=True, needs_energy=True,
                   pins=False),
    "hmc": Sampler("motioncomp.sampling.metropolis", "hmc", HmcOptions, records_stats=True, needs_energy=True,
                  pins=False),
}

# What `motioncomp compose --sampler` takes: every sampler plus the joint-space baseline (sampling/baselines.py).
COMPOSE_CHOICES = (*SAMPLERS, "interpolate-config")


def energy_kind(expert) -> str | None:
    """An expert's parameterisation as the Metropolis samplers see it: ``"energy"`` when it has a callable
    ``energy`` (and declares no other parameterisation), else what it declares, or ``"ε only"``."""
    has = callable(getattr(expert, "energy", None))
    kind = getattr(expert, "parameterisation", "energy" if has else "ε only")
    return kind if kind != "energy" or has else "ε only"


def supported_samplers(denoiser) -> tuple[str, ...]:
    """The registered samplers that can sample ``denoiser`` (a policy or a composition): every one, less those
    that need an energy unless each of its experts has one (what a sampler menu offers)."""
    leaves = getattr(denoiser, "leaves", [denoiser])
    energy = all(energy_kind(leaf) == "energy" for leaf in leaves)
    return tuple(name for name, entry in SAMPLERS.items() if energy or not entry.needs_energy)


def get_sampler(name: str) -> Sampler:
    """The registered sampler ``name``; a one-line error lists the valid names."""
    try:
        return SAMPLERS[name]
    except KeyError:
        raise MotioncompError(f"unknown sampler '{name}' (valid: {', '.join(SAMPLERS)})") from None


def check_options(name: str, options: dict) -> Sampler:
    """The sampler ``name``, after checking that it accepts every key of ``options``; one-line errors."""
    entry = get_sampler(name)
    bad = [k for k in options if k not in entry.option_names()]
    if bad:
        owners = [s for s, e in SAMPLERS.items() if all(k in e.option_names() for k in bad)]
        where = (f"the {owners[0]} sampler only" if len(owners) == 1 else
                 f"the {', '.join(owners)} samplers" if owners else "other samplers")
        raise MotioncompError(f"{', '.join(bad)} {'applies' if len(bad) == 1 else 'apply'} to {where}, not '{name}'")
    return entry


def _given(options: SamplerOptions) -> dict:
    """The fields of ``options`` that differ from their defaults."""
    default = type(options)()
    return {k: v for k, v in asdict(options).items() if v != getattr(default, k)}


def _chosen(self, sampler: str) -> dict:
    """The options given for ``sampler`` (the fields set away from their defaults); a one-line error when
    another sampler's options were set."""
    for f in fields(self):
        given = _given(getattr(self, f.name))
        if given and f.name != sampler:
            flags = ", ".join(f"--{f.name}.{k.replace('_', '-')}" for k in given)
            raise MotioncompError(f"{flags} {'applies' if len(given) == 1 else 'apply'} to --sampler {f.name} "
                                  f"only, not '{sampler}'")
    return _given(getattr(self, sampler)) if sampler in {f.name for f in fields(self)} else {}


# The options of every sampler that has any, one field per sampler (what the CLI's --ula.mcmc-steps, ... set).
SamplerOptionSet = make_dataclass(
    "SamplerOptionSet", [(name, e.options, field(default=e.options())) for name, e in SAMPLERS.items()
                         if fields(e.options)], frozen=True, namespace={"chosen": _chosen})
SamplerOptionSet.__doc__ = "The options of every registered sampler; ``chosen(sampler)`` picks the given ones."
SamplerOptionSet.__module__ = __name__
