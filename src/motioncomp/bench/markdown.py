"""BENCHMARKS.md: one dated section per run, newest first, earlier sections kept."""

from __future__ import annotations

from pathlib import Path

from motioncomp.runtime.files import atomic_write_text

HEADER = (
    "# Benchmarks\n\n"
    "Written by `motioncomp bench`. Each section is one run (newest first); earlier runs are kept so\n"
    "progress can be seen. Times are medians of several runs after warm-up; ratios are measured in the\n"
    "same run. The project's machines are 2 shared CPU cores, so absolute numbers are noisy.\n"
)
SECTION_MARK = "\n## "


def render_rows(rows: list[tuple[str, ...]], header: tuple[str, ...] = ("quantity", "value", "target", "met")) -> str:
    """A Markdown table of ``rows`` under ``header`` (default: quantity, value, target, verdict)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def prepend_section(path: Path, section: str) -> None:
    """Insert ``section`` (starting with ``## title``) above the earlier sections of ``path``."""
    path = Path(path)
    old = path.read_text() if path.exists() else ""
    earlier = old[old.find(SECTION_MARK) + 1 :] if SECTION_MARK in old else ""
    text = HEADER + "\n" + section.strip() + "\n"
    if earlier.strip():
        text += "\n" + earlier.rstrip() + "\n"
    atomic_write_text(path, text)
