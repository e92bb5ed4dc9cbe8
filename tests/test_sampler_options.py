"""Every registered sampler's options are one dataclass: the run function takes exactly its fields, the defaults
validate, every field is documented and settable from the CLI, and bad values are one-line errors there."""

import ast
import inspect
import itertools
import json
import textwrap
from dataclasses import asdict, fields, is_dataclass

import pytest
import torch
from cli_helpers import run_cli
from sampler_cases import energy_product

from motioncomp.runtime.errors import MotioncompError
from motioncomp.sampling.options import SamplerOptions
from motioncomp.sampling.registry import SAMPLERS, SamplerOptionSet
from motioncomp.sampling.steps import NoiseSource

# one bad value per sampler with options: (flag, value, error)
BAD = {
    "ddim": ("eta", "1.5", "ddim eta must be in [0, 1], got 1.5"),
    "ula": ("mcmc-steps", "-1", "ula mcmc_steps must be a non-negative integer, got -1"),
    "uhmc": ("damping", "1.0", "uhmc damping must be in [0, 1), got 1.0"),
    "smc": ("particles", "0", "smc particles must be a positive integer, got 0"),
    "mala": ("cap-scale", "0", "mala cap_scale must be a positive number, got 0.0"),
    "hmc": ("leapfrog", "0", "hmc leapfrog must be a positive integer, got 0"),
}


def _field_docs(cls) -> dict[str, str]:
    """The docstring under each field of ``cls`` (what tyro shows as the flag's help)."""
    body = ast.parse(textwrap.dedent(inspect.getsource(cls))).body[0].body
    return {a.target.id: b.value.value for a, b in itertools.pairwise(body)
            if isinstance(a, ast.AnnAssign) and isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant)}


@pytest.mark.parametrize("name", list(SAMPLERS))
def test_each_sampler_has_a_documented_options_dataclass_whose_defaults_validate(name):
    cls = SAMPLERS[name].options
    assert is_dataclass(cls) and issubclass(cls, SamplerOptions) and cls.SAMPLER == name
    assert cls.__dataclass_params__.frozen
    docs = _field_docs(cls)
    assert set(docs) == {f.name for f in fields(cls)} and all(docs.values())
    resolved = SAMPLERS[name].resolve(100, {})
    levels = getattr(resolved, "levels", (0, 0))
    assert 0 <= levels[0] <= levels[1] <= 99
    json.dumps(asdict(resolved))  # what metadata records


@pytest.mark.parametrize("name", list(SAMPLERS))
def test_the_run_function_takes_exactly_the_fields(name):
    entry, comp = SAMPLERS[name], energy_product()
    run = entry.function()
    x_T = NoiseSource(torch.Generator().manual_seed(0), torch.device("cpu"))((6, 2))

    def go(**options):
        return run(comp, x_T, generator=torch.Generator().manual_seed(1), steps=20, **options)

    # every field at its default, passed explicitly, gives what the defaults give: the function reads them all
    assert torch.equal(go(**asdict(entry.options())), go())
    with pytest.raises(MotioncompError, match=f"{name} takes no option bogus"):
        go(bogus=1)
    params = inspect.signature(run).parameters
    assert [p.kind for p in params.values()][-1] is inspect.Parameter.VAR_KEYWORD
    assert not {f.name for f in fields(entry.options)} & set(params)  # options come only through **options


def test_the_option_set_holds_every_sampler_with_options():
    names = {f.name for f in fields(SamplerOptionSet)}
    assert names == {n for n, e in SAMPLERS.items() if fields(e.options)} and "ddpm" not in names
    chosen = SamplerOptionSet(ula=SAMPLERS["ula"].options(mcmc_steps=3)).chosen("ula")
    assert chosen == {"mcmc_steps": 3}
    with pytest.raises(MotioncompError, match="--ula.mcmc-steps applies to --sampler ula only, not 'smc'"):
        SamplerOptionSet(ula=SAMPLERS["ula"].options(mcmc_steps=3)).chosen("smc")


@pytest.mark.parametrize("command", ["compose", "sample"])
@pytest.mark.parametrize("name", list(BAD))
def test_a_bad_option_is_one_line_through_the_cli(command, name, capsys, tmp_path):
    flag, value, message = BAD[name]
    code, cap = run_cli([command, str(tmp_path / "no_run"), "--out", str(tmp_path / "x.npz"), "--sampler", name,
                         f"--{name}.{flag}", value], capsys)
    assert code == 2 and cap.err.strip() == f"motioncomp: error: {message}"

