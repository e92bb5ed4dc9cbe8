"""BENCHMARKS.md: ``motioncomp bench`` owns one marked block of the file and rewrites only that block.

The block lies between :data:`BEGIN` and :data:`END` (HTML comments, invisible when rendered).
Everything outside it is hand-maintained and kept byte for byte; a file without the block gets
it appended, a missing file is created with a short header.
"""

from __future__ import annotations

from pathlib import Path

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import atomic_write_text

BEGIN = "<!-- bench:begin -->"
END = "<!-- bench:end -->"
HEADER = (
    "# Benchmarks\n\n"
    "The block below is written by `motioncomp bench`, which replaces it on every run. Times are medians of\n"
    "several runs after warm-up; ratios are measured in the same run.\n"
)


def render_rows(rows: list[tuple[str, ...]], header: tuple[str, ...] = ("quantity", "value", "target", "met")) -> str:
    """A Markdown table of ``rows`` under ``header`` (default: quantity, value, target, verdict)."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def block_span(text: str, name: str = "BENCHMARKS.md") -> tuple[int, int] | None:
    """Where bench's block lies in ``text``: (index just after BEGIN, index of END), or None without markers.

    One-line :class:`MotioncompError` when the markers are not exactly one BEGIN followed by one END,
    so a damaged file is never rewritten (``name`` is the file named in the message).
    """
    begins, ends = text.count(BEGIN), text.count(END)
    if begins == ends == 0:
        return None
    start, stop = text.find(BEGIN), text.find(END)
    if begins != 1 or ends != 1 or stop < start:
        raise MotioncompError(f"{name}: expected one '{BEGIN}' line followed by one '{END}' line, found "
                              f"{begins} and {ends}{' in the wrong order' if begins == ends == 1 else ''}; "
                              "fix the markers by hand")
    return start + len(BEGIN), stop


def check_block(path: Path) -> None:
    """Fail early (one line) when ``path`` exists and its bench markers are damaged; see :func:`block_span`."""
    path = Path(path)
    if path.is_file():
        block_span(path.read_text(), str(path))


def replace_block(path: Path, block: str) -> None:
    """Write ``block`` between the bench markers of ``path`` atomically, keeping the rest of the file as it is.

    Without markers the block is appended (after one blank line); a missing file gets :data:`HEADER` first.
    """
    path = Path(path)
    old = path.read_text() if path.exists() else HEADER
    body = "\n" + block.strip("\n") + "\n"
    span = block_span(old, str(path))
    if span is None:
        sep = "" if not old else "\n" if old.endswith("\n") else "\n\n"
        text = old + sep + BEGIN + body + END + "\n"
    else:
        text = old[: span[0]] + body + old[span[1] :]
    atomic_write_text(path, text)
