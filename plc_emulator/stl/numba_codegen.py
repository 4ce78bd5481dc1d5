"""Generate numba-compilable source for one whole PLC scan from STL program objects.

The compiled twin of :mod:`.compiler`: where that one makes a Python function per STEP bound to
the operand lists of a :class:`~plc_emulator.memory.Memory`, this one writes a single function

    stl_scan(I, O, F, R, FU, TP, TEND, STEP, ACTIVE, now_s, FAULTS, RX, DG, DGLEN)

that runs one scan (the current step of every active program, in order, as ``Cpu.scan``) on numpy
copies of the operand image: the areas as int64 arrays, the timer end times as float64 (-inf:
stopped), each program's step and active flag as arrays, ``FAULTS[0]`` the division-by-zero count
and RX, DG, DGLEN the compiled CFM 2 (:mod:`plc_emulator.compiled_functions`). Each statement is
the one :mod:`.compiler` writes, in the same order, so both give the same scan bit for bit
(tests/unit/bench/test_compiled_loop.py). A STEP's early exit (JMP) leaves a one-pass loop.

A construct this generator does not know, or a function module with no compiled twin, raises
:class:`NotCompilable` with the reason; the caller then keeps the interpreted path.
"""
from __future__ import annotations

from . import ast
from .compiler import _CMP_PY, CompileOptions, _Gen

#: CFM numbers with a compiled twin: number -> the name of the function in compiled_functions
COMPILED_CFM = {2: "cfm2_receive"}

HEADER = '''\
import numpy as np
from numba import njit
from plc_emulator.compiled_functions import cfm2_receive, div16, swap16, signed16
'''

ARGS = "I, O, F, R, FU, TP, TEND, STEP, ACTIVE, now_s, FAULTS, RX, DG, DGLEN"


class NotCompilable(Exception):
    """The program uses something the compiled scan does not handle; the message says what."""


def _bit(op) -> str:
    if op.area == "T":
        return f"(now_s < TEND[{op.index}])"
    if op.area == "P":
        return f"ACTIVE[{op.index}]"
    if op.bit is None:
        raise NotCompilable(f"operand {op.text or op.area} is not a bit")
    return f"({op.area}[{op.index}] >> {op.bit} & 1)"


class _NumbaGen(_Gen):
    """The statements of :class:`~.compiler._Gen` in numba's subset of Python: the same statements
    with this module's helpers (the hooks of ``_Gen``), and a NotCompilable for anything else."""

    SWAP = "swap16"
    SIGNED = "signed16"
    NOW = "now_s"
    STOPPED = "-np.inf"

    def __init__(self, programs, options: CompileOptions, set_restarts_active: bool):
        super().__init__(programs, {}, options)
        self.restart = set_restarts_active

    def bit(self, op) -> str:
        return _bit(op)

    def div(self, a: str, b: str) -> str:
        return f"div16({a}, {b}, FAULTS)"

    def word(self, node) -> str:
        if isinstance(node, ast.BinOp) and node.op not in ("AND", "OR", "EXOR", "+", "-", "*", "/") or \
                not isinstance(node, (ast.Ref, ast.Swap, ast.BinOp)):
            raise NotCompilable(f"word expression {type(node).__name__} {getattr(node, 'op', '')}")
        return super().word(node)

    def cond(self, node) -> str:
        if not isinstance(node, (ast.Nop, ast.Bit, ast.Not, ast.All, ast.Any)) and \
                (not isinstance(node, ast.Compare) or node.op not in _CMP_PY):
            raise NotCompilable(f"condition {type(node).__name__}")
        return super().cond(node)

    def actions(self, acts, prog: ast.Program, labels: dict, ind: str) -> None:
        out = self.lines
        for act in acts:
            if isinstance(act, ast.NopAction):
                out.append(ind + "pass")
            elif isinstance(act, ast.SetBit):
                op = act.operand
                if op.bit is None or op.area not in ("I", "O", "F", "R", "FU", "TP"):
                    raise NotCompilable(f"SET/RESET of {op.text or op.area}")
                self.set_bit(act, ind)
            elif isinstance(act, ast.SetTimer):
                self.set_timer(act, ind)
            elif isinstance(act, ast.SetProgram):
                n = act.index
                if act.start:   # Cpu.start_program
                    guard = "True" if self.restart else f"not ACTIVE[{n}]"
                    out.append(f"{ind}if {guard}:")
                    out.append(f"{ind}    ACTIVE[{n}] = True")
                    out.append(f"{ind}    STEP[{n}] = 0")
                else:           # Cpu.stop_program
                    out.append(f"{ind}ACTIVE[{n}] = False")
                    out.append(f"{ind}STEP[{n}] = 0")
            elif isinstance(act, ast.Load):
                bad = next((d for d in act.dests if d.is_bit and d.bit is None), None)
                if bad is not None:
                    raise NotCompilable(f"LOAD ... TO {bad.text or bad.area}")
                self.load_to(act, ind)
            elif isinstance(act, ast.Jump):
                out.append(f"{ind}STEP[{prog.number}] = {labels[act.target]}")
                out.append(f"{ind}break")      # leaves the step's one-pass loop
            elif isinstance(act, ast.Cfm):
                fn = COMPILED_CFM.get(act.number)
                if fn is None:
                    raise NotCompilable(f"CFM {act.number} has no compiled implementation")
                args = ", ".join(self.word(ast.Ref(a)) for a in act.args)
                out.append(f"{ind}{fn}(F, FU, RX, DG, DGLEN{', ' if args else ''}{args})")
            else:
                raise NotCompilable(f"action {type(act).__name__}")

    def step_body(self, prog: ast.Program, k: int, labels: dict) -> None:
        """One STEP as :meth:`~.compiler._Gen.program` writes it, inside ``for _once in range(1):``."""
        step = prog.steps[k]
        ind = "                "
        self.lines.append(f"            for _once in range(1):  # {step.pos.file}:{step.pos.line} "
                          f"STEP {step.name or k}")
        last = len(step.sentences) - 1
        n = prog.number
        advance = [f"STEP[{n}] = {k + 1}"] if k + 1 < len(prog.steps) else [f"ACTIVE[{n}] = False",
                                                                          f"STEP[{n}] = 0"]
        for j, s in enumerate(step.sentences):
            self.lines.append(f"{ind}if {self.cond(s.cond)}:")
            self.actions(s.then, prog, labels, ind + "    ")
            self.lines.append(f"{ind}    pass")
            if j == last:
                self.lines.extend(f"{ind}    {a}" for a in advance)
            if s.othrw is not None:
                self.lines.append(f"{ind}else:")
                self.actions(s.othrw, prog, labels, ind + "    ")
                self.lines.append(f"{ind}    pass")
                if j == last:
                    self.lines.extend(f"{ind}    {a}" for a in advance)
        self.lines.append(f"{ind}pass")

    def scan(self, order: list[int]) -> str:
        self.lines = ["@njit(cache=True)", f"def stl_scan({ARGS}):",
                      "    acc = 0", "    # one pass of the current step of every active program, in order"]
        for n in order:
            prog = self.programs[n]
            labels = {(st.name if st.name is not None else str(k)): k for k, st in enumerate(prog.steps)}
            self.lines.append(f"    if ACTIVE[{n}]:")
            self.lines.append(f"        s = STEP[{n}]")
            for k in range(len(prog.steps)):
                self.lines.append(f"        {'if' if k == 0 else 'elif'} s == {k}:")
                self.step_body(prog, k, labels)
        self.lines.append("    return acc")
        return "\n".join(self.lines) + "\n"


def scan_source(programs: list[ast.Program], options: CompileOptions = CompileOptions(),
                set_restarts_active: bool = False) -> str:
    """Module source (imports and ``stl_scan``) for ``programs``, already checked by the reference
    compiler (a Cpu was built from them); raises :class:`NotCompilable` with the reason."""
    gen = _NumbaGen(programs, options, set_restarts_active)
    try:
        body = gen.scan(sorted(gen.programs))
    except RecursionError:
        raise NotCompilable("expression nested too deeply for the compiled scan") from None
    return HEADER + "\n\n" + body
