"""Compile STL program objects to Python step functions that act directly on the operand image.

Each STEP becomes one Python function, generated as source text and compiled once at load time,
so a scan costs about what a hand-written Python function would. Everything that can be checked
statically (jump targets, program numbers, function modules and their arguments) is checked
here, so a loaded program cannot fail at run time.
"""
from __future__ import annotations

from dataclasses import dataclass

from . import ast
from .errors import StlError, cut

_CMP_PY = {"=": "==", "<>": "!=", "<": "<", "<=": "<=", ">": ">", ">=": ">="}


@dataclass(frozen=True)
class CompileOptions:
    """Semantics choices where FST documentation is silent (see README, Reconstructions)."""

    #: compare words as signed 16-bit integers (False: unsigned, as the arithmetic is)
    signed_compare: bool = False


def _bit(op) -> str:
    if op.area == "T":
        return f"(ctx.now_s < TEND[{op.index}])"
    if op.area == "P":
        return f"ACTIVE[{op.index}]"
    return f"({op.area}[{op.index}] >> {op.bit} & 1)"


@dataclass(frozen=True)
class _Name:
    """A local variable of the generated code standing where an operand would."""

    name: str


class _Gen:
    """The statements of every STEP. The spellings below are what a generated function calls;
    plc_emulator.stl.numba_codegen writes the same statements with its own (its helpers' names)."""

    SWAP = "_swap"              # a word's bytes swapped
    SIGNED = "_s16"             # a word read as signed 16-bit (CompileOptions.signed_compare)
    NOW = "ctx.now_s"           # the scan's time [s]
    STOPPED = "-_inf"           # the end time of a stopped timer

    def __init__(self, programs: list[ast.Program], functions: dict, options: CompileOptions):
        self.programs = {p.number: p for p in programs}
        self.functions = functions
        self.options = options
        self.lines: list[str] = []
        self.tmp = 0

    # expressions --------------------------------------------------------------------------
    def bit(self, op) -> str:
        """A bit operand (a word's bit, a timer running, a program active) as an expression."""
        return _bit(op)

    def div(self, a: str, b: str) -> str:
        """16-bit division, 0xFFFF (counted) for division by zero."""
        return f"_div({a}, {b})"

    def word(self, node) -> str:
        if isinstance(node, ast.Ref):
            op = node.operand
            if isinstance(op, _Name):
                return op.name
            if op.area == "V":
                return str(op.index)
            if op.is_bit:
                return f"(1 if {self.bit(op)} else 0)"
            return f"{op.area}[{op.index}]"
        if isinstance(node, ast.Swap):
            return f"{self.SWAP}({self.word(node.value)})"
        a, b = self.word(node.left), self.word(node.right)
        return {
            "AND": f"({a} & {b})", "OR": f"({a} | {b})", "EXOR": f"({a} ^ {b})",
            "+": f"(({a} + {b}) & 65535)", "-": f"(({a} - {b}) & 65535)",
            "*": f"(({a} * {b}) & 65535)", "/": self.div(a, b),
        }[node.op]

    def load(self, node, target: str, ind: str) -> None:
        """Statements leaving the value of ``node`` in ``target``, left to right as the accumulator
        works: a long chain becomes a run of statements, not one deeply nested expression."""
        chain = []
        while isinstance(node, (ast.BinOp, ast.Swap)):
            chain.append(node)
            node = node.left if isinstance(node, ast.BinOp) else node.value
        self.lines.append(f"{ind}{target} = {self.word(node)}")
        for op in reversed(chain):
            if isinstance(op, ast.Swap):
                self.lines.append(f"{ind}{target} = {self.SWAP}({target})")
                continue
            right = op.right
            if isinstance(right, ast.Ref):
                r = self.word(right)
            else:   # a parenthesised sub-expression: into its own temporary first
                self.tmp += 1
                r = f"t{self.tmp}"
                self.load(right, r, ind)
            step = self.word(ast.BinOp(op.op, ast.Ref(_Name(target)), ast.Ref(_Name(r))))
            self.lines.append(f"{ind}{target} = {step}")

    def cond(self, node) -> str:
        if isinstance(node, ast.Nop):
            return "True"
        if isinstance(node, ast.Bit):
            return self.bit(node.operand)
        if isinstance(node, ast.Not):
            k = 0
            while isinstance(node, ast.Not):   # N N ... N x: only the parity matters
                node, k = node.term, k + 1
            inner = self.cond(node)
            return f"(not {inner})" if k % 2 else inner
        if isinstance(node, ast.All):
            return "(" + " and ".join(self.cond(t) for t in node.terms) + ")"
        if isinstance(node, ast.Any):
            return "(" + " or ".join(self.cond(t) for t in node.terms) + ")"
        a, b = self.word(node.left), self.word(node.right)
        if self.options.signed_compare:
            a, b = f"{self.SIGNED}({a})", f"{self.SIGNED}({b})"
        return f"({a} {_CMP_PY[node.op]} {b})"

    # actions ------------------------------------------------------------------------------
    def set_bit(self, act: ast.SetBit, ind: str) -> None:
        """SET / RESET of a word's bit."""
        op = act.operand
        if act.value:
            self.lines.append(f"{ind}{op.area}[{op.index}] |= {1 << op.bit}")
        else:
            self.lines.append(f"{ind}{op.area}[{op.index}] &= {0xFFFF ^ (1 << op.bit)}")

    def set_timer(self, act: ast.SetTimer, ind: str) -> None:
        """SET Tn [WITH t] (start, with a preselect or TPn's) / RESET Tn (stop)."""
        out = self.lines
        if not act.start:
            out.append(f"{ind}TEND[{act.index}] = {self.STOPPED}")
        elif act.preselect_s is None:
            out.append(f"{ind}TEND[{act.index}] = {self.NOW} + TP[{act.index}] / 100.0")
        else:
            out.append(f"{ind}TP[{act.index}] = {round(act.preselect_s * 100) & 0xFFFF}")
            out.append(f"{ind}TEND[{act.index}] = {self.NOW} + {act.preselect_s!r}")

    def load_to(self, act: ast.Load, ind: str) -> None:
        """LOAD expr TO dest [TO dest ...]: the accumulator into words, or its truth into bits."""
        out = self.lines
        self.load(act.expr, "acc", ind)
        for d in act.dests:
            if d.is_bit:
                out.append(f"{ind}if acc: {d.area}[{d.index}] |= {1 << d.bit}")
                out.append(f"{ind}else: {d.area}[{d.index}] &= {0xFFFF ^ (1 << d.bit)}")
            else:
                out.append(f"{ind}{d.area}[{d.index}] = acc")

    def actions(self, acts, prog: ast.Program, labels: dict, ind: str) -> None:
        out = self.lines
        for act in acts:
            if isinstance(act, ast.NopAction):
                out.append(ind + "pass")
            elif isinstance(act, ast.SetBit):
                self.set_bit(act, ind)
            elif isinstance(act, ast.SetTimer):
                self.set_timer(act, ind)
            elif isinstance(act, ast.SetProgram):
                if act.index not in self.programs:
                    p = act.pos
                    raise StlError(f"P{act.index} is not defined in this program file", p.file, p.line, p.col)
                out.append(f"{ind}ctx.{'start' if act.start else 'stop'}_program({act.index})")
            elif isinstance(act, ast.Load):
                self.load_to(act, ind)
            elif isinstance(act, ast.Jump):
                if act.target not in labels:
                    raise StlError(f"JMP TO {cut(act.target)}: no such step in P{prog.number}",
                                   act.pos.file, act.pos.line, act.pos.col)
                out.append(f"{ind}STEP[{prog.number}] = {labels[act.target]}")
                out.append(f"{ind}return")
            elif isinstance(act, ast.Cfm):
                fm = self.functions.get(act.number)
                if fm is None:
                    raise StlError(f"CFM {act.number}: no such function module "
                                   f"(known: {sorted(self.functions)})", act.pos.file, act.pos.line, act.pos.col)
                if len(act.args) != fm.n_args:
                    raise StlError(f"CFM {act.number} takes {fm.n_args} WITH arguments, found {len(act.args)}",
                                   act.pos.file, act.pos.line, act.pos.col)
                args = ", ".join(self.word(ast.Ref(a)) for a in act.args)
                out.append(f"{ind}CFM[{act.number}](({args}{',' if act.args else ''}))")

    def program(self, prog: ast.Program) -> list[str]:
        labels: dict[str, int] = {}
        for k, step in enumerate(prog.steps):
            key = step.name if step.name is not None else str(k)
            if key in labels:
                raise StlError(f"STEP {cut(key)} defined twice in P{prog.number}",
                               step.pos.file, step.pos.line, step.pos.col)
            labels[key] = k
        names = []
        for k, step in enumerate(prog.steps):
            name = f"p{prog.number}_s{k}"
            names.append(name)
            self.lines.append(f"def {name}():  # {step.pos.file}:{step.pos.line} STEP {step.name or k}")
            last = len(step.sentences) - 1
            if k + 1 < len(prog.steps):
                advance = [f"STEP[{prog.number}] = {k + 1}"]
            else:  # the last step completed without a jump: the program ends
                advance = [f"ACTIVE[{prog.number}] = False", f"STEP[{prog.number}] = 0"]
            for j, s in enumerate(step.sentences):
                self.lines.append(f"    if {self.cond(s.cond)}:")
                self.actions(s.then, prog, labels, "        ")
                if j == last:
                    self.lines.extend("        " + a for a in advance)
                if s.othrw is not None:
                    self.lines.append("    else:")
                    self.actions(s.othrw, prog, labels, "        ")
                    if j == last:
                        self.lines.extend("        " + a for a in advance)
            self.lines.append("")
        return names


def compile_programs(programs: list[ast.Program], namespace: dict, functions: dict,
                     options: CompileOptions = CompileOptions()) -> tuple[dict[int, list], str]:
    """Compile programs into step functions bound to ``namespace``; returns ({n: [step fns]}, source)."""
    gen = _Gen(programs, functions, options)
    try:
        names = {p.number: gen.program(p) for p in programs}
        source = "\n".join(gen.lines)
        code = compile(source, "<stl>", "exec")
    except (RecursionError, MemoryError, SyntaxError) as exc:
        # name the STEP whose generated code failed: its header comment carries file:line
        upto = gen.lines[:getattr(exc, "lineno", None) or len(gen.lines)]
        head = next((ln for ln in reversed(upto) if ln.startswith("def ")), "")
        where = head.split("# ", 1)[1].split(" STEP")[0] if "# " in head else "<program>:0"
        file, _, line = where.rpartition(":")
        raise StlError("expression nested too deeply to compile", file or where, int(line or 0), 1) from None
    exec(code, namespace)  # noqa: S102 - source generated above from validated program objects
    return {n: [namespace[f] for f in fns] for n, fns in names.items()}, source
