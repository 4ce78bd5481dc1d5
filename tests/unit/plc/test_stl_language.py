"""The STL language one semantic at a time (REFERENCE section 2), and load-time errors."""
from __future__ import annotations

import pytest

from plc_emulator.cpu import Cpu, CpuOptions
from plc_emulator.stl import StlError, parse_source


def run(src: str, scans: int = 1, options: CpuOptions = CpuOptions(), setup=None, dt: float = 0.01) -> Cpu:
    cpu = Cpu(parse_source(src, "t.awl"), options=options)
    if setup:
        setup(cpu.memory)
    for k in range(scans):
        cpu.scan(k * dt)
    return cpu


def test_then_without_if_is_if_nop_and_step_advances():
    cpu = run("STEP 0\n THEN SET O1.0\nSTEP 1\n IF NOP THEN SET O1.1", scans=1)
    assert cpu.memory.bit("O1.0") and not cpu.memory.bit("O1.1") and cpu.step[0] == 1


def test_one_step_per_scan_and_program_ends_after_last_step():
    cpu = run("STEP 0\n THEN SET O1.0\nSTEP 1\n THEN SET O1.1", scans=2)
    assert cpu.memory.bit("O1.1") and not cpu.active[0]


def test_false_last_sentence_retries_step():
    cpu = run("STEP 0\n IF I1.0 THEN SET O1.0\nSTEP 1\n THEN SET O1.1", scans=5)
    assert cpu.step[0] == 0 and not cpu.memory.bit("O1.0")


def test_true_sentence_executes_then_passes_to_next():
    cpu = run("STEP 0\n IF NOP THEN SET O1.0\n IF I1.0 THEN SET O1.1", scans=3)
    assert cpu.memory.bit("O1.0") and not cpu.memory.bit("O1.1") and cpu.step[0] == 0


def test_othrw_runs_when_false_and_completes():
    cpu = run("STEP 0\n IF I1.0 THEN SET O1.0 OTHRW SET O1.1\nSTEP 1\n THEN JMP TO 1", scans=2)
    assert not cpu.memory.bit("O1.0") and cpu.memory.bit("O1.1") and cpu.step[0] == 1


def test_and_or_not_parentheses():
    src = "STEP 0\n IF ( I1.0 OR I1.1 ) AND N I1.2 THEN SET O1.0\n IF I1.0 OR I1.1 AND I1.2 THEN SET O1.1"

    def setup(m):
        m.set_bit("I1.1", True)
    cpu = run(src, setup=setup)
    assert cpu.memory.bit("O1.0")
    assert not cpu.memory.bit("O1.1"), "AND binds tighter than OR: I1.0 OR (I1.1 AND I1.2)"


@pytest.mark.parametrize("op,a,b,expected", [
    ("=", 5, 5, True), ("<>", 5, 5, False), ("<", 4, 5, True), ("<=", 5, 5, True),
    (">", 5, 5, False), (">=", 6, 5, True), ("<", 0xFFFF, 1, False),
])
def test_word_comparisons_unsigned(op, a, b, expected):
    cpu = run(f"STEP 0\n IF ( R1 {op} R2 ) THEN SET O1.0 OTHRW NOP",
              setup=lambda m: (m.set_word("R1", a), m.set_word("R2", b)))
    assert cpu.memory.bit("O1.0") is expected


def test_signed_compare_option():
    from plc_emulator.stl.compiler import CompileOptions
    opts = CpuOptions(compile=CompileOptions(signed_compare=True))
    cpu = run("STEP 0\n IF ( R1 < V1 ) THEN SET O1.0 OTHRW NOP", options=opts,
              setup=lambda m: m.set_word("R1", 0xFFFF))
    assert cpu.memory.bit("O1.0"), "0xFFFF is -1 when compared signed"


def test_accumulator_arithmetic_wraps_16_bit():
    src = ("STEP 0\n THEN LOAD V65535 + V2 TO R1 LOAD V1 - V2 TO R2 LOAD V300 * V300 TO R3 "
           "LOAD V7 / V2 TO R4 LOAD V7 / V0 TO R5 LOAD V4660 SWAP TO R6 LOAD ( V12 OR V3 ) AND V5 TO R7")
    cpu = run(src)
    w = cpu.memory.word
    assert (w("R1"), w("R2"), w("R3"), w("R4")) == (1, 0xFFFF, 90000 % 65536, 3)
    assert w("R5") == 0xFFFF and cpu.faults["div_zero"] == 1
    assert w("R6") == 0x3412 and w("R7") == (12 | 3) & 5


def test_load_bit_and_to_bit():
    cpu = run("STEP 0\n THEN LOAD I1.3 TO O2.0 LOAD V0 TO O2.1", setup=lambda m: (m.set_bit("I1.3", True),
                                                                                   m.set_bit("O2.1", True)))
    assert cpu.memory.bit("O2.0") and not cpu.memory.bit("O2.1")


def test_set_reset_bits_and_words():
    cpu = run("STEP 0\n THEN SET O128.15 SET F3.2 RESET O128.0", setup=lambda m: m.set_word("OW128", 1))
    assert cpu.memory.word("OW128") == 0x8000 and cpu.memory.word("FW3") == 4


def test_timer_runs_on_injected_clock():
    src = "STEP 0\n THEN SET T5 WITH 0.1s\nSTEP 1\n IF N T5 THEN SET O1.0"
    cpu = Cpu(parse_source(src))
    cpu.scan(1.00)
    cpu.scan(1.05)
    assert not cpu.memory.bit("O1.0") and cpu.memory.word("TP5") == 10
    cpu.scan(1.0999)
    assert not cpu.memory.bit("O1.0")
    cpu.scan(1.1001)
    assert cpu.memory.bit("O1.0")


def test_timer_constant_preselect_and_reset():
    cpu = Cpu(parse_source("STEP 0\n THEN SET T1 WITH V50\nSTEP 1\n THEN RESET T1\nSTEP 2\n THEN NOP"))
    cpu.scan(0.0)
    assert cpu.memory.bit("T1", 0.49) and not cpu.memory.bit("T1", 0.51)
    cpu.scan(0.01)
    assert not cpu.memory.bit("T1", 0.02)


def test_set_program_starts_runs_same_scan_and_restarts_after_end():
    src = ("PROGRAM P0\nSTEP 0\n THEN SET P2\nSTEP 1\n THEN JMP TO 0\n"
           "PROGRAM P2\nSTEP 0\n THEN LOAD R1 + V1 TO R1")
    cpu = run(src, scans=1)
    assert cpu.memory.word("R1") == 1 and not cpu.active[2], "P2 ran in the scan that started it, then ended"
    cpu = run(src, scans=4)
    assert cpu.memory.word("R1") == 2


def test_set_program_while_running_keeps_it_unless_configured():
    src = ("PROGRAM P0\nSTEP 0\n THEN SET P1 JMP TO 0\n"
           "PROGRAM P1\nSTEP 0\n THEN SET O1.0\nSTEP 1\n THEN SET O1.1\nSTEP 2\n THEN JMP TO 2")
    assert run(src, scans=3).memory.bit("O1.1")
    assert not run(src, scans=3, options=CpuOptions(set_restarts_active=True)).memory.bit("O1.1")


def test_reset_program_and_labels():
    src = ("PROGRAM P0\nSTEP start\n THEN SET P1\nSTEP stop\n THEN RESET P1 JMP TO start\n"
           "PROGRAM P1\nSTEP 0\n THEN LOAD R1 + V1 TO R1\nSTEP 1\n THEN JMP TO 0")
    cpu = run(src, scans=2)
    assert not cpu.active[1] and cpu.step[0] == 0


def test_program_status_bit_in_condition():
    cpu = run("PROGRAM P0\nSTEP 0\n IF P1 THEN SET O1.0 OTHRW SET O1.1\nPROGRAM P1\nSTEP 0\n THEN NOP")
    assert cpu.memory.bit("O1.1")


def test_comments_and_case_insensitive():
    cpu = run('step 0 " a comment\n  then set o1.0 " another\n')
    assert cpu.memory.bit("O1.0")


@pytest.mark.parametrize("src,line,col,fragment", [
    ("STEP 0\n THEN SET X1.0", 2, 11, "unknown operand"),
    ("STEP 0\n THEN SET O600.0", 2, 11, "out of range"),
    ("STEP 0\n THEN SET O1.16", 2, 11, "bit 16 out of range"),
    ("STEP 0\n THEN SET I1.0", 2, 11, "cannot SET the input"),
    ("STEP 0\n IF R1 THEN NOP", 2, 8, "comparison operator"),
    ("STEP 0\n THEN LOAD V1 TO V2", 2, 18, "cannot write"),
    ("STEP 0\n THEN LOAD V1", 2, 14, "expected TO"),
    ("STEP 0\n THEN JMP TO 7", 2, 14, "no such step"),
    ("STEP 0\n THEN CFM 9", 2, 7, "no such function module"),
    ("STEP 0\n THEN CFM 2 WITH V1", 2, 7, "takes 2 WITH arguments, found 1"),
    ("STEP 0\n THEN CFM 2 WITH V1 WITH V2 WITH V3", 2, 7, "takes 2 WITH arguments, found 3"),
    ("STEP 0\n IF ( I1.0 THEN NOP", 2, 12, "')'"),
    ("STEP 0\n", 2, 1, "IF or THEN"),
    ("IF I1.0 THEN NOP", 1, 1, "STEP"),
    ("STEP 0\n THEN SET P9", 2, 11, "P9 is not defined"),
    ("STEP 0\n THEN SET O1.0 @", 2, 16, "unexpected character"),
    ("STEP 0\n THEN SET T1 WITH fast", 2, 19, "a time such as"),
])
def test_errors_name_file_line_column(src, line, col, fragment):
    from plc_emulator.station import Station
    with pytest.raises(StlError) as err:
        Station(parse_source(src, "bad.awl"))
    e = err.value
    assert fragment in str(e)
    assert e.file == "bad.awl" and e.line == line, str(e)
    assert e.col == col, str(e)


def test_many_negations_keep_parity_and_long_chains_load():
    src = "STEP 0\n IF " + "N " * 3001 + "I1.0 THEN SET O1.0 OTHRW SET O1.1\n"
    cpu = run(src)
    assert cpu.memory.bit("O1.0"), "3001 negations of a 0 input are true"
    cpu = run("STEP 0\n THEN LOAD V1 " + "+ V2 " * 400 + "TO R1")
    assert cpu.memory.word("R1") == 801, "a 400-term chain evaluates left to right"
    cpu = run("STEP 0\n THEN LOAD V10 - ( V2 * V3 ) SWAP TO R1")
    assert cpu.memory.word("R1") == (10 - 6) << 8


def test_too_deep_parentheses_is_a_load_error_not_a_crash():
    src = "STEP 0\n THEN LOAD " + "( " * 3000 + "V1" + " )" * 3000 + " TO R1"
    with pytest.raises(StlError, match="nested too deeply") as err:
        parse_source(src, "deep.awl")
    assert err.value.file == "deep.awl" and err.value.line == 2


class _Recorder:
    """A function module taking ``n_args`` WITH arguments; records what each call got."""

    def __init__(self, n_args: int):
        self.n_args, self.calls = n_args, []

    def call(self, args: tuple) -> None:
        self.calls.append(args)


@pytest.mark.parametrize("with_args, expected", [("", ()), (" WITH V7", (7,)), (" WITH V7 WITH R1", (7, 42))],
                         ids=["none", "one", "two"])
def test_cfm_passes_its_with_arguments_as_a_tuple_of_words(with_args, expected):
    """A CFM of no, one or two WITH arguments calls its module with a tuple of that many word values
    (one argument is a tuple of one, not the bare word)."""
    fm = _Recorder(len(expected))
    cpu = Cpu(parse_source(f"STEP 0\n THEN CFM 5{with_args}\n", "t.awl"), functions={5: fm})
    cpu.memory.areas["R"][1] = 42
    cpu.scan(0.0)
    assert fm.calls == [expected]
