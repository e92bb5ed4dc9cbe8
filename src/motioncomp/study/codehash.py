"""Code hashes: a short hash of the code of modules, docstrings, comments and formatting aside.

A stage puts :func:`code_hash` of the modules it runs into its config, so a change to the code
reruns exactly the stages whose code changed (see :mod:`motioncomp.study.cache`).
"""

from __future__ import annotations

import ast
import functools
import hashlib
import importlib
from pathlib import Path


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


def _package_root(name: str) -> Path:
    return Path(importlib.import_module(name.split(".")[0]).__file__).parent


@functools.lru_cache(maxsize=None)
def _file_hash(path: Path) -> str:
    tree = _strip_docstrings(ast.parse(path.read_text(), filename=str(path)))
    return hashlib.sha256(ast.dump(tree).encode()).hexdigest()


def code_hash(*names: str) -> str:
    """A short hash of the code of modules/packages ``names`` (a package means every file below it).

    Files are named relative to their top-level package, so the hash does not depend on where
    the code is installed.
    """
    files = {(str(path.relative_to(_package_root(n))), path) for n in names for path in _files(n)}
    h = hashlib.sha256()
    for rel, path in sorted(files):
        h.update(rel.encode())
        h.update(_file_hash(path).encode())
    return h.hexdigest()[:16]


def source_hash(*modules) -> str:
    """:func:`code_hash` of module objects."""
    return code_hash(*(m.__name__ for m in modules))
