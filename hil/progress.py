"""A tiny progress bar for long runs: draws on a terminal (stderr), silent when not a TTY or in CI.

Updating is cheap enough to call every control tick: the bar is redrawn only when the shown
permille changes and at most every ``min_interval_s`` seconds of the injected clock.
"""
from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import IO, TypeVar

T = TypeVar("T")
_FALSE = {"", "0", "false", "no", "off"}


def in_ci(env: Mapping[str, str] | None = None) -> bool:
    """Whether the CI environment variable is set to a true-ish value."""
    value = (os.environ if env is None else env).get("CI")
    return value is not None and value.strip().lower() not in _FALSE


def _is_tty(stream: IO[str]) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class ProgressBar:
    """Progress towards ``total`` (any unit, e.g. simulated seconds) drawn as ``label [####   ]  42%``."""

    def __init__(self, total: float, label: str = "", *, stream: IO[str] | None = None,
                 enabled: bool | None = None, width: int = 30, min_interval_s: float = 0.1,
                 env: Mapping[str, str] | None = None, clock: Callable[[], float] = time.monotonic,
                 unit: str = "") -> None:
        """Bar to ``total``; ``enabled`` None: on iff ``stream`` (default stderr) is a TTY and not CI."""
        if not total > 0:
            raise ValueError(f"progress total must be > 0, got {total}")
        self.total = float(total)
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.enabled = (_is_tty(self.stream) and not in_ci(env)) if enabled is None else bool(enabled)
        self.width = int(width)
        self.min_interval_s = float(min_interval_s)
        self.unit = unit
        self._clock = clock
        self._done = 0.0
        self._shown = -1
        self._last_draw = -float("inf")
        self._closed = False

    def update(self, done: float) -> None:
        """Set progress to ``done`` (same unit as total); redraws only when something visible changed."""
        self._done = done
        if not self.enabled:
            return
        permille = int(1000 * min(max(done / self.total, 0.0), 1.0))
        if permille == self._shown:
            return
        now = self._clock()
        if permille < 1000 and now - self._last_draw < self.min_interval_s:
            return
        self._shown = permille
        self._last_draw = now
        self._draw(permille)

    def advance(self, step: float = 1.0) -> None:
        """Add ``step`` to the progress."""
        self.update(self._done + step)

    def _draw(self, permille: int) -> None:
        filled = self.width * permille // 1000
        bar = "#" * filled + " " * (self.width - filled)
        unit = f" {self.unit}" if self.unit else ""
        text = f"\r{self.label} [{bar}] {permille / 10:5.1f}%  {self._done:.6g}/{self.total:.6g}{unit}"
        self.stream.write(text)
        self.stream.flush()

    def close(self) -> None:
        """Finish the line (draws the final state once); no output when disabled."""
        if self._closed:
            return
        self._closed = True
        if self.enabled:
            permille = int(1000 * min(max(self._done / self.total, 0.0), 1.0))
            self._draw(permille)
            self.stream.write("\n")
            self.stream.flush()

    def __enter__(self) -> ProgressBar:
        """Use as a context manager; the line is finished on exit."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Finish the line."""
        self.close()


def progress(items: Iterable[T], total: int | None = None, label: str = "", **kw: object) -> Iterator[T]:
    """Iterate over ``items`` while advancing a ``ProgressBar`` (``total`` defaults to ``len(items)``)."""
    if total is None:
        total = len(items)  # type: ignore[arg-type]
    with ProgressBar(max(total, 1), label, **kw) as bar:  # type: ignore[arg-type]
        for item in items:
            yield item
            bar.advance()
