"""Primitive specs: mixtures of (scaled) superpositions of primitives.

Grammar (whitespace ignored)::

    spec  := part ("|" part)*              a mixture: each demonstration comes from one part
    part  := term ("&" term)* [":" weight]  a superposition: the terms' displacements add up
    term  := name ["*" scale]              a primitive, its displacement times scale (default 1)

e.g. ``reach+x|reach+y``, ``reach+x:2|reach+y:1``, ``reach+x&circle-yz``,
``reach+x*0.75&circle-yz*0.25|shake+z``. Weights are > 0 (equal when omitted), scales >= 0.

Parameters of a whole spec form one fixed-width vector: every term of every part owns its own
columns (``param_names``, e.g. ``part0.reach+x.distance``), and a demonstration drawn from part
``i`` fills only part ``i``'s columns, the rest NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motioncomp.data.primitives import Primitive, get_primitive, valid_names_message
from motioncomp.runtime.errors import MotioncompError


def _fmt(x: float) -> str:
    return format(float(x), "g")


@dataclass(frozen=True)
class Term:
    """One primitive with a scale factor."""

    primitive: Primitive
    scale: float = 1.0

    @property
    def name(self) -> str:
        """Canonical name: the primitive's, with its ``*scale`` unless 1."""
        return self.primitive.name + ("" if self.scale == 1.0 else f"*{_fmt(self.scale)}")


@dataclass(frozen=True)
class Part:
    """A superposition of terms: the sum of their scaled displacements."""

    terms: tuple[Term, ...]
    weight: float = 1.0

    @property
    def name(self) -> str:
        """Canonical name: the terms joined by ``&``."""
        return "&".join(t.name for t in self.terms)

    @property
    def n_params(self) -> int:
        """Number of sampled parameters over all terms."""
        return sum(len(t.primitive.param_names) for t in self.terms)

    def sample_params(self, rng: np.random.Generator) -> np.ndarray:
        """The concatenated parameters of all terms, (n_params,)."""
        return np.concatenate([t.primitive.sample_params(rng) for t in self.terms])

    def displacement(self, s: np.ndarray, params: np.ndarray) -> np.ndarray:
        """Sum over terms of scale * displacement, (len(s), 3)."""
        s = np.asarray(s, dtype=np.float64)
        out = np.zeros((len(s), 3))
        i = 0
        for t in self.terms:
            k = len(t.primitive.param_names)
            out += t.scale * t.primitive.displacement(s, params[i:i + k])
            i += k
        return out


@dataclass(frozen=True)
class Spec:
    """A parsed spec: a mixture of parts with weights."""

    parts: tuple[Part, ...]

    @property
    def weights(self) -> np.ndarray:
        """The parts' weights as given (unnormalised)."""
        return np.array([p.weight for p in self.parts])

    @property
    def probabilities(self) -> np.ndarray:
        """The parts' mixture probabilities (weights normalised to sum to 1)."""
        return self.weights / self.weights.sum()

    @property
    def names(self) -> list[str]:
        """Canonical name of each part (the label names)."""
        return [p.name for p in self.parts]

    @property
    def canonical(self) -> str:
        """Canonical spec string; weights shown only when they differ."""
        same = len(set(self.weights.tolist())) == 1
        return "|".join(p.name + ("" if same else f":{_fmt(p.weight)}") for p in self.parts)

    def __str__(self) -> str:
        return self.canonical

    @property
    def param_names(self) -> list[str]:
        """Column names of the fixed-width parameter vector."""
        names = []
        for i, part in enumerate(self.parts):
            for j, t in enumerate(part.terms):
                dup = sum(u.primitive.name == t.primitive.name for u in part.terms) > 1
                tag = t.primitive.name + (f"#{j}" if dup else "")
                names += [f"part{i}.{tag}.{p}" for p in t.primitive.param_names]
        return names

    def _columns(self, label: int) -> slice:
        start = sum(p.n_params for p in self.parts[:label])
        return slice(start, start + self.parts[label].n_params)

    def sample_label(self, rng: np.random.Generator) -> int:
        """A part index drawn with the mixture probabilities."""
        return int(rng.choice(len(self.parts), p=self.probabilities))

    def sample_params(self, label: int, rng: np.random.Generator) -> np.ndarray:
        """Parameters (P,) for part ``label``, NaN in the other parts' columns."""
        params = np.full(len(self.param_names), np.nan)
        params[self._columns(label)] = self.parts[label].sample_params(rng)
        return params

    def sample(self, rng: np.random.Generator) -> tuple[int, np.ndarray]:
        """A label and its parameter vector (P,)."""
        label = self.sample_label(rng)
        return label, self.sample_params(label, rng)

    def displacement(self, s: np.ndarray, label: int, params: np.ndarray) -> np.ndarray:
        """Displacement (len(s), 3) of part ``label`` with the full parameter vector ``params``."""
        return self.parts[label].displacement(s, np.asarray(params)[self._columns(label)])

    def describe(self) -> dict:
        """JSON-ready description: the canonical string, parts, weights and parameter ranges."""
        return {
            "spec": self.canonical,
            "parts": [
                {"name": p.name, "weight": p.weight, "probability": float(pr),
                 "terms": [{**t.primitive.describe(), "scale": t.scale} for t in p.terms]}
                for p, pr in zip(self.parts, self.probabilities)
            ],
            "param_names": self.param_names,
        }


def _number(text: str, what: str, spec: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise MotioncompError(f"bad {what} '{text}' in spec '{spec}'") from None
    if not np.isfinite(value):
        raise MotioncompError(f"{what} must be finite in spec '{spec}', got '{text}'")
    return value


def _suffix(text: str, sep: str, what: str, spec: str, positive: bool) -> tuple[str, float]:
    """Split ``name<sep>number`` into (name, number), default 1.0; the number must be > 0 (``positive``) or >= 0."""
    if sep not in text:
        return text, 1.0
    head, _, tail = text.rpartition(sep)
    value = _number(tail, what, spec)
    if value < 0 or (positive and value == 0):
        raise MotioncompError(f"{what}s must be {'> 0' if positive else '>= 0'} in spec '{spec}', got {tail}")
    return head, value


def parse_spec(text: str) -> Spec:
    """Parse a spec string (see the module docstring); bad input raises :class:`MotioncompError`."""
    spec = "".join(str(text).split())
    if not spec:
        raise MotioncompError(f"empty primitive spec; valid primitives: {valid_names_message()}")
    parts = []
    for part_text in spec.split("|"):
        body, weight = _suffix(part_text, ":", "weight", spec, positive=True)
        terms = []
        for term_text in body.split("&"):
            name, scale = _suffix(term_text, "*", "scale", spec, positive=False)
            if not name:
                raise MotioncompError(f"missing primitive name in spec '{spec}'; valid: {valid_names_message()}")
            terms.append(Term(get_primitive(name), scale))
        parts.append(Part(tuple(terms), weight))
    return Spec(tuple(parts))
