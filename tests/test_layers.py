"""Package layering: every module belongs to a layer, imports only its own package and lower layers, and no
import cycle exists between modules.

The layers follow the pipeline, bottom to top (:data:`LAYERS`); packages in one layer are siblings and do
not import each other. Checked statically (every ``import`` statement, including the lazy ones inside
functions and those under ``TYPE_CHECKING``) and at run time (a fresh interpreter imports every module of
a package, then ``sys.modules`` is inspected, so an indirect import through a third package is caught too).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

import motioncomp

ROOT = Path(motioncomp.__file__).parent
FACE = "motioncomp"  # the package's own __init__: its version and error type, importable from every layer
LAYERS: tuple[tuple[str, ...], ...] = (
    ("runtime",),  # errors, atomic files, devices and threads, signals, workers, memory, faults
    (FACE,),
    ("robot",),
    ("scene",),  # obstacles, the scene's MuJoCo model, torch kinematics and distances (robot + runtime only)
    ("trajectories",),
    ("data",),
    ("model",),
    ("diffusion",),
    ("sampling",),
    ("constraints",),  # trajectory costs as experts (scene geometry + the denoiser protocol)
    ("toy",),
    ("metrics", "execution", "export"),
    ("deploy",),  # ONNX export of a run and the ONNX Runtime policy (above export: its atomic directories)
    ("viz",),
    ("fit",),
    ("commands",),
    ("bench", "study"),
    ("explore",),
    ("cli",),
)
LAYER = {pkg: i for i, layer in enumerate(LAYERS) for pkg in layer}
TORCH_MODELS_AND_SAMPLERS = ("model", "diffusion", "sampling")
# Rules beyond the order: numpy-only packages stay free of the torch stack; samplers reach networks only
# through the denoiser protocol; figures are drawn only by the study and the CLI; the study is run only by the CLI.
EXTRA_FORBIDDEN: dict[str, tuple[str, ...]] = {
    "metrics": TORCH_MODELS_AND_SAMPLERS, "execution": TORCH_MODELS_AND_SAMPLERS,
    "export": TORCH_MODELS_AND_SAMPLERS, "sampling": ("model",), "toy": ("model",),
    "fit": ("viz",), "commands": ("viz",), "bench": ("viz",), "explore": ("viz", "study"),
}


def package_of(module: str) -> str:
    """The layer key of a dotted module name: its first package below motioncomp, or the face."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else FACE


def allowed(importer: str, imported: str) -> bool:
    """Whether a module of package ``importer`` may import one of package ``imported``."""
    if importer == imported:
        return True
    if imported not in LAYER or importer not in LAYER:
        return False
    return LAYER[imported] < LAYER[importer] and imported not in EXTRA_FORBIDDEN.get(importer, ())


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@cache
def modules() -> dict[str, Path]:
    """Every module of the package by dotted name."""
    return {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


def _resolve(name: str) -> str | None:
    """The module a dotted import name refers to (``motioncomp.x.f`` -> ``motioncomp.x``), or None."""
    while name and name not in modules():
        name = name.rpartition(".")[0]
    return name or None


@cache
def static_imports(module: str) -> frozenset[str]:
    """The motioncomp modules that ``module``'s source imports anywhere (lazy and TYPE_CHECKING imports too)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(modules()[module].read_text())):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{a.name}" for a in node.names]  # a name or a submodule
        out |= {m for n in names if n.startswith(FACE) and (m := _resolve(n)) and m != module}
    return frozenset(out)


def cycles() -> list[list[str]]:
    """Strongly connected components of more than one module in the static import graph (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in static_imports(v):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for m in modules():
        if m not in index:
            visit(m)
    return found


def upward_imports(importer: str, loaded: set[str]) -> list[str]:
    """The modules in ``loaded`` that a module of package ``importer`` may not import."""
    return sorted(m for m in loaded if not allowed(importer, package_of(m)))


def test_every_module_is_in_a_layer_and_only_the_face_is_loose():
    packages = {package_of(m) for m in modules()}
    assert packages - set(LAYER) == set(), "modules in no layer: add the package to LAYERS"
    loose = sorted(p.name for p in ROOT.glob("*.py") if p.name != "__init__.py")
    assert loose == []


def test_no_import_cycles():
    assert cycles() == []


@pytest.mark.parametrize("module", sorted(modules()))
def test_static_imports_go_down_the_layers(module):
    assert upward_imports(package_of(module), set(static_imports(module))) == []


def _import_code(package: str) -> str:
    names = [m for m in modules() if package_of(m) == package]
    return ("import importlib, json, sys\n"
            f"for m in {names!r}: importlib.import_module(m)\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('motioncomp'))))")


@pytest.fixture(scope="module")
def imported() -> dict[str, subprocess.CompletedProcess]:
    """Per package: a fresh interpreter that imported all of its modules (all started at once)."""
    procs = {p: subprocess.Popen([sys.executable, "-c", _import_code(p)], stdout=subprocess.PIPE,
                                 stderr=subprocess.PIPE, text=True) for p in LAYER}
    out = {}
    for p, proc in procs.items():
        stdout, stderr = proc.communicate(timeout=600)
        out[p] = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("package", sorted(LAYER))
def test_importing_a_package_alone_loads_only_lower_layers(package, imported):
    run = imported[package]
    assert run.returncode == 0, run.stderr[-2000:]
    loaded = set(json.loads(run.stdout.strip().splitlines()[-1]))
    assert {m for m in modules() if package_of(m) == package} <= loaded
    assert upward_imports(package, loaded - {FACE}) == []  # Python runs the face before any submodule


def test_the_rules_catch_violations_and_cycles(monkeypatch):
    assert upward_imports("sampling", {"motioncomp.model.dit"}) == ["motioncomp.model.dit"]
    assert upward_imports("metrics", {"motioncomp.viz.paths", "motioncomp.sampling.ddpm"}) == [
        "motioncomp.sampling.ddpm", "motioncomp.viz.paths"]
    assert upward_imports("cli", {"motioncomp.viz.paths", "motioncomp.study.plan"}) == []
    assert upward_imports("study", {"motioncomp.cli.main"}) == ["motioncomp.cli.main"]
    assert upward_imports("metrics", {"motioncomp.execution.checks"}) == ["motioncomp.execution.checks"]  # siblings
    assert upward_imports("robot", {"motioncomp.newpkg.x"}) == ["motioncomp.newpkg.x"]  # in no layer
    assert upward_imports("data", {"motioncomp"}) == []
    fake = {"motioncomp.a": frozenset({"motioncomp.b"}), "motioncomp.b": frozenset({"motioncomp.c"}),
            "motioncomp.c": frozenset({"motioncomp.a"}), "motioncomp.d": frozenset({"motioncomp.a"})}
    monkeypatch.setitem(globals(), "static_imports", fake.__getitem__)
    monkeypatch.setitem(globals(), "modules", lambda: fake)
    assert cycles() == [["motioncomp.a", "motioncomp.b", "motioncomp.c"]]
