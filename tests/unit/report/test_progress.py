"""Progress bar: draws on a TTY, silent on a pipe or in CI, cheap redraw policy."""
from __future__ import annotations

import io

import pytest

from hil.progress import ProgressBar, in_ci, progress


class FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_silent_when_not_a_tty():
    s = io.StringIO()
    with ProgressBar(100, "lap", stream=s, env={}) as bar:
        for i in range(101):
            bar.update(i)
    assert s.getvalue() == ""
    assert not bar.enabled


def test_silent_in_ci_even_on_a_tty():
    s = FakeTTY()
    with ProgressBar(10, stream=s, env={"CI": "true"}) as bar:
        bar.update(10)
    assert s.getvalue() == ""
    assert in_ci({"CI": "1"}) and not in_ci({"CI": "false"}) and not in_ci({})


def test_draws_on_a_tty_and_finishes_the_line():
    s = FakeTTY()
    clock = iter(float(i) for i in range(1000))  # 1 s per call: never throttled
    with ProgressBar(200.0, "lap", stream=s, env={}, clock=lambda: next(clock), width=10, unit="s") as bar:
        bar.update(50.0)
        bar.update(50.0)  # unchanged permille: no redraw
        bar.update(200.0)
    out = s.getvalue()
    frames = out.split("\r")[1:]
    assert len(frames) == 3  # 25 %, 100 %, final draw on close
    assert frames[0] == "lap [##        ]  25.0%  50/200 s"
    assert frames[1].startswith("lap [##########] 100.0%")
    assert out.endswith("\n")


def test_throttled_by_clock():
    s = FakeTTY()
    bar = ProgressBar(1000, stream=s, env={}, clock=lambda: 0.0, min_interval_s=0.1)
    for i in range(1, 1000):
        bar.update(i)  # clock never advances: only the first change draws
    assert s.getvalue().count("\r") == 1
    bar.update(1000)  # completion always draws
    assert s.getvalue().count("\r") == 2


def test_iterator_wrapper_and_bad_total():
    s = FakeTTY()
    assert list(progress(range(5), stream=s, env={}, clock=iter(range(100)).__next__)) == [0, 1, 2, 3, 4]
    assert "100.0%" in s.getvalue()
    with pytest.raises(ValueError, match="total"):
        ProgressBar(0)
