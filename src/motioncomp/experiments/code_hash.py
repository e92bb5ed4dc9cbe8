"""Hashes of the library's code, so a cached stage reruns when the code that computes it changes.

A stage's config names the code it runs (:data:`CODE`: which subpackages or modules), and
:func:`code_hash` hashes their syntax trees with docstrings removed. Comments, docstrings and
formatting do not change the hash; any change to what the code does (an activation, a sampler
formula, a default) does, and so invalidates that stage and everything downstream of it.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib
from pathlib import Path

# What each kind of stage runs. Upstream code is covered by the dependency chain (a policy's hash
# includes its dataset's), so each entry lists only the code of its own step.
CODE: dict[str, tuple[str, ...]] = {
    "data": ("motioncomp.robot", "motioncomp.data", "motioncomp.io"),
    "train": ("motioncomp.model", "motioncomp.diffusion", "motioncomp.data.split", "motioncomp.device"),
    "sample": ("motioncomp.sampling", "motioncomp.diffusion", "motioncomp.model"),
    "video": ("motioncomp.viz.video", "motioncomp.robot"),
    "toy2d": ("motioncomp.experiments.toy2d", "motioncomp.experiments.toy_mlp", "motioncomp.experiments.analytic",
              "motioncomp.sampling"),
}


def _strip_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body
                and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return tree


def _files(name: str) -> list[Path]:
    module = importlib.import_module(name)
    path = Path(module.__file__)
    return sorted(path.parent.rglob("*.py")) if path.name == "__init__.py" else [path]


@functools.lru_cache(maxsize=None)
def _file_hash(path: Path) -> str:
    tree = _strip_docstrings(ast.parse(path.read_text(), filename=str(path)))
    return hashlib.sha256(ast.dump(tree).encode()).hexdigest()


def code_hash(*names: str) -> str:
    """A short hash of the code of modules/packages ``names`` (a package means every file below it)."""
    root = Path(importlib.import_module("motioncomp").__file__).parent
    h = hashlib.sha256()
    for path in sorted({p for n in names for p in _files(n)}):
        h.update(str(path.relative_to(root)).encode())
        h.update(_file_hash(path).encode())
    return h.hexdigest()[:16]


def stage_code(kind: str) -> str:
    """:func:`code_hash` of the code a stage of ``kind`` (a key of :data:`CODE`) runs."""
    return code_hash(*CODE[kind])
