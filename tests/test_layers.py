"""Package layering: each package imported in isolation pulls in only the packages it may depend on.

Two checks per package: at run time (a fresh interpreter imports every module of the package, then
``sys.modules`` is inspected) and statically (every ``import`` statement in its files, including
the lazy ones inside functions, which the run-time check cannot see).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

import motioncomp

ROOT = Path(motioncomp.__file__).parent
TORCH_MODELS_AND_SAMPLERS = ("motioncomp.model", "motioncomp.diffusion", "motioncomp.sampling")
VIZ_USERS = ("study", "cli")

# package -> motioncomp packages/modules it must not import (beyond the rules for every package below)
FORBIDDEN: dict[str, tuple[str, ...]] = {
    "robot": TORCH_MODELS_AND_SAMPLERS,
    "data": TORCH_MODELS_AND_SAMPLERS,
    "metrics": TORCH_MODELS_AND_SAMPLERS,
    "io": TORCH_MODELS_AND_SAMPLERS,
    "execution": TORCH_MODELS_AND_SAMPLERS,
    "export": TORCH_MODELS_AND_SAMPLERS,
    "model": ("motioncomp.diffusion", "motioncomp.sampling"),
    "diffusion": ("motioncomp.sampling",),
    "sampling": ("motioncomp.model",),
    "toy": ("motioncomp.model",),
}
PACKAGES = ("errors", "io", "device", "robot", "data", "metrics", "execution", "export", "model", "diffusion",
            "sampling", "toy", "viz", "fit", "workflows", "bench", "study", "explore", "cli")
TOP = ("study", "explore")  # only cli imports these


def _forbidden(package: str) -> tuple[str, ...]:
    rules = FORBIDDEN.get(package, ())
    if package != "cli":
        rules += ("motioncomp.cli",)  # nothing imports cli
        rules += tuple(f"motioncomp.{top}" for top in TOP if top != package)
    if package not in VIZ_USERS and package != "viz":
        rules += ("motioncomp.viz",)
    return rules


def _files(package: str) -> list[Path]:
    path = ROOT / package
    return sorted(path.rglob("*.py")) if path.is_dir() else [path.with_suffix(".py")]


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _require(package: str) -> None:
    if not (ROOT / package).is_dir() and not (ROOT / f"{package}.py").is_file():
        pytest.skip(f"motioncomp.{package} does not exist in this tree (yet)")


def _violations(modules: set[str], package: str) -> list[str]:
    return sorted(m for m in modules for bad in _forbidden(package) if m == bad or m.startswith(bad + "."))


def _static_imports(path: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}  # from motioncomp import viz
    return {m for m in out if m.startswith("motioncomp")}


@pytest.mark.parametrize("package", PACKAGES)
def test_static_imports_follow_the_layers(package):
    _require(package)
    bad = {str(p.relative_to(ROOT)): _violations(_static_imports(p), package) for p in _files(package)}
    assert not {k: v for k, v in bad.items() if v}


def _import_code(package: str) -> str:
    modules = [_module_name(p) for p in _files(package)]
    return ("import importlib, json, sys\n"
            f"for m in {modules!r}: importlib.import_module(m)\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('motioncomp'))))")


@pytest.fixture(scope="module")
def imported() -> dict[str, subprocess.CompletedProcess]:
    """Per existing package: a fresh interpreter that imported all of its modules (all started at once)."""
    present = [p for p in PACKAGES if (ROOT / p).is_dir() or (ROOT / f"{p}.py").is_file()]
    procs = {p: subprocess.Popen([sys.executable, "-c", _import_code(p)], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True) for p in present}
    out = {}
    for p, proc in procs.items():
        stdout, stderr = proc.communicate(timeout=600)
        out[p] = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("package", PACKAGES)
def test_importing_a_package_alone_loads_only_allowed_packages(package, imported):
    _require(package)
    run = imported[package]
    assert run.returncode == 0, run.stderr[-2000:]
    loaded = set(json.loads(run.stdout.strip().splitlines()[-1]))
    assert {_module_name(p) for p in _files(package)} <= loaded
    assert not _violations(loaded, package)


def test_the_rules_catch_a_violation():
    assert _violations({"motioncomp.model.dit"}, "sampling") == ["motioncomp.model.dit"]
    assert _violations({"motioncomp.viz.paths", "motioncomp.sampling.ddpm"}, "metrics") == [
        "motioncomp.sampling.ddpm", "motioncomp.viz.paths"]
    assert _violations({"motioncomp.viz.paths", "motioncomp.cli.main"}, "cli") == []
    assert _violations({"motioncomp.cli.main"}, "study") == ["motioncomp.cli.main"]
    assert _violations({"motioncomp.modelling"}, "sampling") == []  # a prefix is not a package
