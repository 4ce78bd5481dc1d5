"""The CPU: one scan runs one pass of the current step of every active program P0..P15, in order."""
from __future__ import annotations

import math
from dataclasses import dataclass

from .memory import Memory
from .stl import ast
from .stl.compiler import CompileOptions, compile_programs
from .stl.operands import N_PROGRAMS


@dataclass(frozen=True)
class CpuOptions:
    """Scan semantics that FST documentation leaves open (each listed in README, Reconstructions)."""

    #: SET Pn on a program that is still running restarts it at step 0 (False: it keeps running)
    set_restarts_active: bool = False
    compile: CompileOptions = CompileOptions()


def _swap(x: int) -> int:
    return (x & 0xFF) << 8 | x >> 8


def _s16(x: int) -> int:
    return x - 0x10000 if x & 0x8000 else x


class Cpu:
    """Runs compiled programs on a :class:`Memory`; time comes only from ``scan(now_s)``.

    At power-on P0 is active at step 0 and every other program is stopped. A program started
    by a lower-numbered one during a scan runs in that same scan. Division by zero gives 0xFFFF
    and is counted in ``faults['div_zero']``; nothing a loaded program does can raise.
    """

    def __init__(self, programs: list[ast.Program], memory: Memory | None = None,
                 functions: dict | None = None, options: CpuOptions = CpuOptions()):
        self.memory = memory or Memory()
        self.options = options
        self.functions = functions or {}
        self.now_s = 0.0
        self.scans = 0
        self.step = [0] * N_PROGRAMS
        self.active = [False] * N_PROGRAMS
        self.faults = {"div_zero": 0}
        self.programs = list(programs)   # the program objects, for a compiled twin of the scan
        ns = dict(self.memory.areas)
        ns.update(TEND=self.memory.timer_end_s, STEP=self.step, ACTIVE=self.active, ctx=self,
                  CFM={n: f.call for n, f in self.functions.items()}, _swap=_swap, _s16=_s16,
                  _div=self._div, _inf=math.inf)
        self.steps, self.source = compile_programs(programs, ns, self.functions, options.compile)
        self._order = sorted(self.steps.items())
        if 0 in self.steps:
            self.active[0] = True

    def _div(self, a: int, b: int) -> int:
        if b == 0:
            self.faults["div_zero"] += 1
            return 0xFFFF
        return a // b

    def start_program(self, n: int) -> None:
        """SET Pn: start program n at step 0 (see CpuOptions for a program already running)."""
        if not self.active[n] or self.options.set_restarts_active:
            self.active[n] = True
            self.step[n] = 0

    def stop_program(self, n: int) -> None:
        """RESET Pn: stop program n."""
        self.active[n] = False
        self.step[n] = 0

    def scan(self, now_s: float) -> None:
        """Run one pass of every active program at simulated time ``now_s`` [s]."""
        self.now_s = now_s
        active, step = self.active, self.step
        for n, steps in self._order:
            if active[n]:
                steps[step[n]]()
        self.scans += 1
