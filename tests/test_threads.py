"""Torch's thread count from the free cores (motioncomp.runtime.threads), with the machine probes replaced."""

from __future__ import annotations

import itertools

import pytest
import torch

from motioncomp.runtime import threads as th
from motioncomp.runtime.errors import MotioncompError


@pytest.mark.parametrize("cores, load, expected", [
    (2, 0.0, 2), (2, 0.3, 2), (2, 0.6, 1), (2, 1.0, 1), (2, 2.0, 1), (2, 7.0, 1),
    (16, 0.0, 16), (16, 4.2, 12), (16, 15.9, 1), (1, 0.0, 1), (8, -1.0, 8),
])
def test_choose_threads_takes_the_free_cores_rounded_at_least_one(cores, load, expected):
    assert th.choose_threads(cores, load) == expected


def test_choose_threads_rejects_no_cores():
    with pytest.raises(MotioncompError):
        th.choose_threads(0, 0.0)


def _machine(monkeypatch, cores: int, running: list[int], minute: float, cpu_count: int | None = None):
    """Probes of a machine with ``cores`` usable cores, these successive /proc/loadavg runnable counts (this
    process included) and this one-minute load average."""
    readings = itertools.cycle(running)
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    monkeypatch.setattr(th, "usable_cores", lambda: cores)
    monkeypatch.setattr(th.os, "getloadavg", lambda: (minute, minute, minute))
    monkeypatch.setattr(th.os, "cpu_count", lambda: cpu_count or cores)
    monkeypatch.setattr(th.time, "sleep", lambda s: None)

    class Reading:
        def __enter__(self):
            return self

        def __exit__(self, *a):
            return False

        def read(self):
            return f"{minute} {minute} {minute} {next(readings)}/200 12345\n"

    monkeypatch.setattr("builtins.open", lambda path, *a, **k: Reading())


def test_a_second_job_that_just_started_gets_the_free_core(monkeypatch):
    # The one-minute average has not caught up yet; the runnable count sees the other training's 1 thread.
    _machine(monkeypatch, cores=2, running=[2, 2, 3, 2, 1], minute=0.1)
    assert th.other_load(2) == 1
    choice = th.thread_choice(None)
    assert (choice.threads, choice.cores, choice.explicit, choice.oversubscribed) == (1, 2, False, False)


def test_a_waiting_job_still_counts_through_the_minute_average(monkeypatch):
    _machine(monkeypatch, cores=2, running=[1] * th.SAMPLES, minute=1.8)
    assert th.thread_choice(None).threads == 1


def test_a_quiet_machine_gets_every_core(monkeypatch):
    _machine(monkeypatch, cores=2, running=[1] * th.SAMPLES, minute=0.05)
    choice = th.thread_choice(None)
    assert choice.threads == 2 and not choice.oversubscribed


def test_the_load_of_a_bigger_machine_is_scaled_to_this_process_cores(monkeypatch):
    # 33 runnable (32 others) on a 64-core host, 4 cores ours: 2 cores' worth of others on ours.
    _machine(monkeypatch, cores=4, running=[33] * th.SAMPLES, minute=20.0, cpu_count=64)
    assert th.other_load(4) == pytest.approx(2.0)
    assert th.thread_choice(None).threads == 2


def test_explicit_threads_win_and_oversubscription_warns(monkeypatch, capsys):
    _machine(monkeypatch, cores=2, running=[7] * th.SAMPLES, minute=6.9)
    before = torch.get_num_threads()
    try:
        choice = th.use_threads(2)
        assert (choice.threads, choice.explicit, torch.get_num_threads()) == (2, True, 2)
        assert "oversubscribed" in capsys.readouterr().err
        choice = th.use_threads(None)
        assert (choice.threads, torch.get_num_threads()) == (1, 1)
        err = capsys.readouterr().err
        assert "oversubscribed" in err and "load 6.9" in err and "1 torch thread chosen" in err
        assert th.use_threads(None, progress=False).oversubscribed and capsys.readouterr().err == ""  # --no-progress
        assert th.use_threads(None, progress=True).oversubscribed and capsys.readouterr().err == ""  # not a terminal
        monkeypatch.setattr(th.sys.stderr, "isatty", lambda: True, raising=False)
        th.use_threads(None, progress=True)
        assert "oversubscribed" in capsys.readouterr().err  # beside the progress bars
    finally:
        torch.set_num_threads(before)


@pytest.mark.parametrize("minute", [0.0, 0.3, 1.0])
def test_no_warning_when_the_cores_are_free(monkeypatch, capsys, minute):
    _machine(monkeypatch, cores=2, running=[1] * th.SAMPLES, minute=minute)
    before = torch.get_num_threads()
    try:
        th.use_threads(None)
    finally:
        torch.set_num_threads(before)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("bad", [0, -1, 1.5, True])
def test_bad_thread_counts_are_one_line_errors(bad):
    with pytest.raises(MotioncompError, match="--threads"):
        th.thread_choice(bad)


def test_omp_num_threads_counts_as_explicit_and_threads_for_restores_torch(monkeypatch):
    _machine(monkeypatch, cores=2, running=[1] * th.SAMPLES, minute=0.0)
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    assert th.thread_choice(None) == th.ThreadChoice(1, 2, 0.0, True)
    assert th.thread_choice(2).threads == 2  # --threads beats the environment
    monkeypatch.setenv("OMP_NUM_THREADS", "bogus")
    assert th.thread_choice(None).threads == 2 and not th.thread_choice(None).explicit
    before = torch.get_num_threads()
    with th.threads_for(None) as choice:
        assert torch.get_num_threads() == choice.threads == 2
    assert torch.get_num_threads() == before
