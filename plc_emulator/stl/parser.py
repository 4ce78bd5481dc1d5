"""Recursive-descent parser: STL tokens -> :mod:`plc_emulator.stl.ast` program objects."""
from __future__ import annotations

import re
from pathlib import Path

from . import ast
from .errors import StlError
from .lexer import Token, tokenize
from .operands import parse_operand

_SENTENCE_END = {"IF", "THEN", "OTHRW", "STEP", "PROGRAM", ""}
_ACTIONS = {"SET", "RESET", "LOAD", "JMP", "CFM", "NOP"}
_CMP = {"=", "<>", "<", "<=", ">", ">="}
_ARITH = {"AND": "AND", "OR": "OR", "EXOR": "EXOR", "+": "+", "-": "-", "*": "*", "/": "/"}
_TIME = re.compile(r"^(\d+(?:\.\d+)?)(S|MS)$")


class Parser:
    """Parse one source text; use :func:`parse_source` or :func:`parse_file`."""

    def __init__(self, source: str, file: str):
        self.file = file
        self.toks = tokenize(source, file)
        self.i = 0

    # --- token helpers ---------------------------------------------------------------------
    @property
    def tok(self) -> Token:
        return self.toks[self.i]

    def next(self) -> Token:
        t = self.toks[self.i]
        self.i = min(self.i + 1, len(self.toks) - 1)
        return t

    def error(self, expected: str, tok: Token | None = None) -> StlError:
        t = tok or self.tok
        found = "end of file" if t.kind == "eof" else repr(t.text)
        return StlError(f"expected {expected}, found {found}", self.file, t.line, t.col)

    def expect(self, word: str) -> Token:
        if self.tok.upper != word:
            raise self.error(word)
        return self.next()

    def pos(self, t: Token | None = None) -> ast.Pos:
        t = t or self.tok
        return ast.Pos(self.file, t.line, t.col)

    def operand(self, what: str = "an operand"):
        t = self.tok
        if t.kind != "word":
            raise self.error(what)
        try:
            op = parse_operand(t.text)
        except ValueError as exc:
            raise StlError(str(exc), self.file, t.line, t.col) from None
        self.next()
        return op, t

    # --- grammar ---------------------------------------------------------------------------
    def parse(self) -> list[ast.Program]:
        programs: list[ast.Program] = []
        if self.tok.upper != "PROGRAM":
            programs.append(ast.Program(0, pos=self.pos()))
            self.steps(programs[-1])
        while self.tok.kind != "eof":
            start = self.expect("PROGRAM")
            op, t = self.operand("a program number such as P0")
            if op.area != "P":
                raise StlError(f"expected a program such as P0, found {t.text!r}", self.file, t.line, t.col)
            if any(p.number == op.index for p in programs):
                raise StlError(f"program P{op.index} defined twice", self.file, t.line, t.col)
            programs.append(ast.Program(op.index, pos=self.pos(start)))
            self.steps(programs[-1])
        return programs

    def steps(self, prog: ast.Program) -> None:
        while self.tok.upper == "STEP":
            start = self.next()
            name = None
            if self.tok.kind == "word" and self.tok.upper not in _SENTENCE_END | _ACTIONS:
                name = self.next().upper
            step = ast.Step(name, [], self.pos(start))
            while self.tok.upper in ("IF", "THEN"):
                step.sentences.append(self.sentence())
            if not step.sentences:
                raise self.error("IF or THEN (a step needs at least one sentence)")
            prog.steps.append(step)
        if not prog.steps:
            raise self.error("STEP")
        if self.tok.kind != "eof" and self.tok.upper != "PROGRAM":
            raise self.error("STEP, IF, THEN or an action")

    def sentence(self) -> ast.Sentence:
        start = self.tok
        cond: object = ast.Nop()
        if self.tok.upper == "IF":
            self.next()
            if self.tok.upper != "THEN":  # an empty IF reads as IF NOP
                cond = self.condition()
        self.expect("THEN")
        then = self.actions()
        othrw = None
        if self.tok.upper == "OTHRW":
            self.next()
            othrw = self.actions()
        return ast.Sentence(cond, then, othrw, self.pos(start))

    # conditions: OR of AND of terms (AND binds tighter)
    def condition(self):
        terms = [self.conjunction()]
        while self.tok.upper == "OR":
            self.next()
            terms.append(self.conjunction())
        return terms[0] if len(terms) == 1 else ast.Any(tuple(terms))

    def conjunction(self):
        terms = [self.term()]
        while self.tok.upper == "AND":
            self.next()
            terms.append(self.term())
        return terms[0] if len(terms) == 1 else ast.All(tuple(terms))

    def term(self):
        negations = 0
        while self.tok.upper == "N":   # iterative: any number of N without recursion
            self.next()
            negations += 1
        node = self._plain_term()
        for _ in range(negations):
            node = ast.Not(node)
        return node

    def _plain_term(self):
        t = self.tok
        if t.upper == "NOP":
            self.next()
            return ast.Nop()
        if t.text == "(":
            self.next()
            inner = self.condition()
            if self.tok.text != ")":
                raise self.error("')' closing the '(' at %d:%d" % (t.line, t.col))
            self.next()
            return inner
        if t.kind != "word":
            raise self.error("a condition (bit, comparison, N, NOP or '(')")
        op, tok = self.operand("a bit or a word comparison")
        if self.tok.text in _CMP:
            if op.is_bit:
                raise StlError(f"cannot compare the bit {tok.text!r} as a word", self.file, tok.line, tok.col)
            cmp = self.next().text
            right, rt = self.operand("a word or constant after " + cmp)
            if right.is_bit:
                raise StlError(f"cannot compare the bit {rt.text!r} as a word", self.file, rt.line, rt.col)
            return ast.Compare(cmp, ast.Ref(op), ast.Ref(right))
        if not op.is_bit or op.area == "V":
            raise self.error(f"a comparison operator after the word {tok.text!r}")
        return ast.Bit(op)

    # actions
    def actions(self) -> list:
        acts = []
        while self.tok.upper in _ACTIONS:
            acts.append(self.action())
        if not acts:
            raise self.error("an action (SET, RESET, LOAD, JMP, CFM or NOP)")
        if self.tok.upper not in _SENTENCE_END:
            raise self.error("an action (SET, RESET, LOAD, JMP, CFM or NOP)")
        return acts

    def action(self):
        t = self.next()
        kw = t.upper
        if kw == "NOP":
            return ast.NopAction()
        if kw in ("SET", "RESET"):
            return self.set_reset(kw == "SET")
        if kw == "LOAD":
            expr = self.expression()
            dests = []
            while self.tok.upper == "TO":
                self.next()
                op, dt = self.operand("a destination after TO")
                if op.area in ("V", "I", "FU", "T", "P"):
                    raise StlError(f"cannot write to {dt.text!r}", self.file, dt.line, dt.col)
                dests.append(op)
            if not dests:
                raise self.error("TO after the LOAD expression")
            return ast.Load(expr, tuple(dests))
        if kw == "JMP":
            self.expect("TO")
            target = self.tok
            if target.kind != "word":
                raise self.error("a step number or label after JMP TO")
            self.next()
            return ast.Jump(target.upper, self.pos(target))
        # CFM n WITH arg ...
        num = self.tok
        if num.kind != "word" or not num.text.isdigit():
            raise self.error("a function module number after CFM")
        self.next()
        args = []
        while self.tok.upper == "WITH":
            self.next()
            op, _ = self.operand("an argument after WITH")
            args.append(op)
        return ast.Cfm(int(num.text), tuple(args), self.pos(t))

    def set_reset(self, value: bool):
        op, t = self.operand("a bit, timer or program")
        if op.area == "T":
            preselect = None
            if value and self.tok.upper == "WITH":
                self.next()
                w = self.tok
                m = _TIME.match(w.upper)
                if m:
                    preselect = float(m.group(1)) / (1000.0 if m.group(2) == "MS" else 1.0)
                else:
                    try:
                        c = parse_operand(w.text)
                    except ValueError:
                        c = None
                    if c is None or c.area != "V":
                        raise self.error("a time such as 0.1s, 100ms or a constant V10 (0.01 s units)")
                    preselect = c.index / 100.0
                self.next()
            return ast.SetTimer(op.index, value, preselect)
        if op.area == "P":
            return ast.SetProgram(op.index, value, self.pos(t))
        if op.area == "I":
            verb = "SET" if value else "RESET"
            raise StlError(f"cannot {verb} the input {t.text!r}: inputs are read-only "
                           f"(did you mean the condition IF {t.text}?)", self.file, t.line, t.col)
        if op.bit is None:
            raise StlError(f"SET/RESET needs a bit, timer or program, found the word {t.text!r}",
                           self.file, t.line, t.col)
        return ast.SetBit(op, value)

    # word expressions, evaluated left to right as the accumulator does; SWAP is postfix
    def expression(self):
        value = self.primary()
        while True:
            up = self.tok.upper if self.tok.kind == "word" else self.tok.text
            if up == "SWAP":
                self.next()
                value = ast.Swap(value)
            elif up in _ARITH:
                self.next()
                value = ast.BinOp(_ARITH[up], value, self.primary())
            else:
                return value

    def primary(self):
        t = self.tok
        if t.text == "(":
            self.next()
            inner = self.expression()
            if self.tok.text != ")":
                raise self.error("')' closing the '(' at %d:%d" % (t.line, t.col))
            self.next()
            return inner
        op, _ = self.operand("a word, constant or '('")
        return ast.Ref(op)


def parse_source(source: str, file: str = "<program>") -> list[ast.Program]:
    """Parse STL source text into programs; raises StlError naming file:line:col."""
    parser = Parser(source, file)
    try:
        return parser.parse()
    except (RecursionError, MemoryError):
        t = parser.tok
        raise StlError("parentheses nested too deeply to load", file, t.line, t.col) from None


def parse_file(path: str | Path) -> list[ast.Program]:
    """Parse an .awl file; raises StlError naming file:line:col, OSError when unreadable."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise StlError(f"not a UTF-8 text file ({exc.reason})", str(p), 1, 1) from None
    return parse_source(text, str(p))
