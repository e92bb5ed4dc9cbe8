"""``motioncomp reproduce``: the paper's whole study, cached stage by stage, ending in a report."""

from __future__ import annotations

from pathlib import Path
from typing import Literal


def reproduce(
    preset: Literal["quick", "paper", "smoke"] = "quick",
    out: Path = Path("runs/paper"),
    only: str | None = None,
    device: str = "auto",
    progress: bool = True,
    threads: int | None = None,
) -> None:
    """Reproduce the paper: generate the datasets, train the policies, compose, evaluate, plot, render, report.

    Writes report.md, a self-contained report.html, results.json (every number in the report),
    PNG figures and MP4 videos into OUT. Each stage is reused when its output exists and its
    recorded config matches, so a second run, or one after an interruption, skips finished work
    (training resumes). Presets: quick (default, a 2-core CPU, about 20 minutes), paper (DiT-S,
    long training, for a GPU), smoke (tiny, about a minute, meaningless numbers).

    Args:
        preset: Sizes of the run.
        out: Output directory.
        only: Run only these experiments (comma-separated: toy2d, table1, table2, fig4, fig5; table3 = fig4,fig5).
        device: auto (cuda, then mps, then cpu), cpu, cuda, ...
        progress: Show progress bars inside the stages.
        threads: torch CPU threads (default: torch's, all cores; 1 is much faster on a busy shared machine).
    """
    from motioncomp.experiments.reproduce import reproduce as run

    result = run(preset=preset, out=out, only=only, device=device, progress=progress,
              threads=threads)
    ran = sum(s == "ran" for s in result["stages"].values())
    print(f"report: {result['report_md']} and {result['report_html']} (results: {result['results']}); "
          f"{ran} stages ran, {len(result['stages']) - ran} reused, {result['seconds']:.1f} s")


COMMANDS = {"reproduce": reproduce}
