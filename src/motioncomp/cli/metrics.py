"""CLI commands for this stage of the pipeline (filled in by its issue)."""

from __future__ import annotations

COMMANDS: dict = {}
