"""The cyclic garbage collector paused over a lock-step run.

A run allocates tens of thousands of small tuples (the frame schedule, the tape's rows, the plan's
snapshots) and almost no reference cycles. Each allocation burst lets CPython's collector run a
full collection over every object the process holds (numba's and scipy's included, over a
million): profiles of the compiled 3-DOF DR2 run showed single collections of about 90 ms in a
0.8 s run. Paused, nothing is lost that reference counting does not free at once; the collector is
restored as it was, also on an error, and collects at its next trigger after the run.
"""
from __future__ import annotations

import gc
from contextlib import contextmanager


@contextmanager
def gc_paused():
    """Disable the cyclic collector inside the block; restore its state (enabled or not) after it."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
