"""``motioncomp bench``: the speed benchmarks, written to their block of BENCHMARKS.md."""

from __future__ import annotations

from pathlib import Path
from typing import Literal


def bench(
    quick: bool = False,
    out: Path = Path("BENCHMARKS.md"),
    json: Path | None = None,
    device: Literal["cpu", "cuda", "auto"] = "cpu",
    threads: int | None = None,
    reproduce_dir: Path = Path("runs/paper"),
    overwrite: bool = False,
    levels: tuple[int, ...] = (10, 20, 50, 100),
) -> None:
    """Measure FK, IK, MMD-FK, training and (composed) sampling speed against the project's targets.

    Every figure is a median of several runs after warm-up, and every ratio is measured in the
    same run (the matmul peak, the single-policy cost). This run's dated section replaces the
    block between `<!-- bench:begin -->` and `<!-- bench:end -->` in OUT; the rest of OUT is kept
    as it is (a file without the block gets it appended). The end-to-end `reproduce` stage times
    are read from REPRODUCE_DIR/results.json, not rerun.

    Args:
        quick: Fewer repeats and smaller sizes (a few minutes instead of ~15).
        out: Markdown file whose bench block gets the results (created if missing).
        json: Also write every raw number to this JSON file.
        device: Where to run the network benchmarks (auto: cuda if available).
        threads: CPU threads for torch (default: OMP_NUM_THREADS if set, else the cores other processes leave free).
        reproduce_dir: Output folder of the last `motioncomp reproduce` run.
        overwrite: Replace an existing file at --json (in OUT only the bench block is ever replaced).
        levels: The K of the ddpm-K / ddim-K rows: 250 composed trajectories timed against the FLOP floor, and
            their MMD-FK against ddpm-100's interval on the reproduce run's policies (docs/samplers.md, "Fewer levels").
    """
    from motioncomp.commands.checks import check_bench
    from motioncomp.commands.outputs import hold_outputs

    hold_outputs([("--out", out), ("--json", json)], lambda: check_bench(out, json, overwrite, reproduce_dir, levels))
    from motioncomp.bench.markdown import check_block
    from motioncomp.bench.run import run_benchmarks
    from motioncomp.bench.summary import write_benchmarks
    from motioncomp.runtime.device import resolve_device
    from motioncomp.runtime.threads import threads_for
    from motioncomp.study.layout import RunLayout

    check_block(out)  # damaged markers fail now, not after the measurements
    run = RunLayout(reproduce_dir)  # the study knows its folders; bench gets plain paths through it
    with threads_for(threads):
        result = run_benchmarks(quick=quick, device=str(resolve_device(device)), reproduce=run,
                                results_file=run.results(), levels=levels)
    write_benchmarks(result, out, json)
    print(f"wrote {out}")


COMMANDS = {"bench": bench}
