"""Tabular recordings as they come: the text of a CSV-like file split into a header and rows of fields.

A recording logged by a robot, a ROS node or a spreadsheet may be separated by commas, semicolons,
tabs or runs of spaces, start with ``#`` comment lines (our own 1 kHz stream CSV does), carry a UTF-8
byte-order mark, hold blank lines between motions, or be gzip-compressed (``.csv.gz``).
:func:`read_table` accepts all of these and returns the header and the rows as strings; which
columns hold what is :mod:`motioncomp.export.table_columns`'s business. Everything else (binary
bytes, text that is not UTF-8, a header without data, rows of another width) is a one-line
:class:`MotioncompError` naming the file and, where there is one, the line.
"""

from __future__ import annotations

import csv
import gzip
import io
import zlib
from dataclasses import dataclass
from pathlib import Path

from motioncomp.runtime.errors import MotioncompError
from motioncomp.runtime.files import read_bytes_limited

MAX_BYTES = 1 << 30  # a recording larger than 1 GiB is not read into memory
DELIMITERS = {"\t": "tab", ";": "semicolon", ",": "comma"}  # tried in this order; then whitespace


@dataclass(frozen=True)
class Table:
    """A file's header (column names, stripped, BOM removed), its rows of fields, and how it was split."""

    path: Path
    header: list[str]
    rows: list[list[str]]
    lines: list[int]  # the 1-based line number of each row in the file
    delimiter: str  # "comma", "semicolon", "tab" or "whitespace"
    comments: list[str]  # the ``#`` lines before the header, without the ``#``


def read_text(path: Path) -> str:
    """The text of ``path`` (gunzipped for ``.gz``), UTF-8 with or without a BOM; one-line errors otherwise
    (a missing or non-regular file, over :data:`MAX_BYTES` even once gunzipped, binary bytes, not UTF-8)."""
    path = Path(path)
    data = read_bytes_limited(path, MAX_BYTES, "recording")
    if path.suffix == ".gz":
        try:
            with gzip.GzipFile(fileobj=io.BytesIO(data)) as f:
                data = f.read(MAX_BYTES + 1)
        except (OSError, EOFError, zlib.error) as e:
            raise MotioncompError(f"cannot read {path}: not a valid gzip file ({e})") from None
        if len(data) > MAX_BYTES:
            raise MotioncompError(f"{path} is over {MAX_BYTES >> 20} MiB once gunzipped; split the recording")
    if b"\x00" in data[:65536]:
        raise MotioncompError(f"{path} holds binary data (a NUL byte), not a text recording")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise MotioncompError(f"{path} is not UTF-8 text: byte 0x{data[e.start]:02x} on line {line} "
                              "(save it as UTF-8)") from None


def _split(line: str, delimiter: str) -> list[str]:
    if delimiter == "whitespace":
        return line.split()
    return [f.strip() for f in next(csv.reader([line], delimiter=delimiter, skipinitialspace=True))]


def sniff_delimiter(header: str, samples: list[str]) -> str:
    """The delimiter that splits ``header`` and one of the first data lines into the same number (> 1) of fields."""
    for d in DELIMITERS:
        width = len(_split(header, d))
        if width > 1 and any(len(_split(s, d)) == width for s in samples):
            return d
    if len(header.split()) > 1:
        return "whitespace"
    raise MotioncompError(f"cannot tell how the columns are separated in the header '{header[:80]}' "
                          "(tried tab, semicolon, comma and whitespace)")


def read_table(path: Path) -> Table:
    """The header and rows of the delimited text file ``path`` (see the module docstring)."""
    path = Path(path)
    comments, header, body = [], None, []
    for number, raw in enumerate(read_text(path).splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue  # blank lines (some loggers put one between motions)
        if line.startswith("#"):
            if header is None:
                comments.append(line[1:].strip())
            continue
        if header is None:
            header = (number, line)
        else:
            body.append((number, line))
    if header is None or not body:
        raise MotioncompError(f"{path}: expected a header row and at least one frame, "
                              f"got {'nothing' if header is None else 'a header only'}")
    d = sniff_delimiter(header[1], [line for _, line in body[:5]])
    names = [h.strip().strip('"') for h in _split(header[1], d)]
    rows = []
    for number, line in body:
        fields = _split(line, d)
        if len(fields) != len(names):
            raise MotioncompError(f"{path}: line {number} has {len(fields)} fields, the header {len(names)}")
        rows.append(fields)
    return Table(path, names, rows, [n for n, _ in body], DELIMITERS.get(d, d), comments)
