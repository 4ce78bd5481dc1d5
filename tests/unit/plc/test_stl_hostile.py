"""Hostile program text (issue 12, item 9): every bad program is one StlError line naming file:line:col.

Each load runs inside ``bounded`` (under 2 s and 64 MB), and the emulator and the ``hil`` commands
that take a program exit 2 with that one line.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import plc_emulator
from fuzz_bounds import bounded
from plc_emulator.__main__ import main as emulator_main
from plc_emulator.station import Station
from plc_emulator.stl import StlError, parse_file, parse_source

#: the root of the package under test (the emulator subprocess must run the same code)
CODE_ROOT = Path(plc_emulator.__file__).resolve().parents[1]
CFM_5000_DIGITS = "STEP 0\n THEN CFM " + "9" * 5000 + " WITH V1024 WITH V4\n"
PRESELECT_400_DIGITS = "STEP 0\n THEN SET T1 WITH " + "9" * 400 + "s\n"


def load(src: str, file: str = "hostile.awl") -> Station:
    """Parse and compile, as loading a program into the emulator does."""
    return Station(parse_source(src, file))


def load_file(path: Path) -> Station:
    """Read, parse and compile a program file."""
    return Station(parse_file(path))


def assert_one_line(err, file: str, line: int | None = None, col: int | None = None) -> str:
    """``err`` is an StlError whose message is one short line starting ``file:line:col:``."""
    assert isinstance(err, StlError), f"expected a load error, got {err!r}"
    msg = str(err)
    assert "\n" not in msg and len(msg) < 200 + len(file), msg
    assert msg.startswith(f"{file}:{err.line}:{err.col}: ") and err.line >= 1 and err.col >= 1, msg
    assert line is None or err.line == line, msg
    assert col is None or err.col == col, msg
    return err.reason


def refused(src: str, line: int | None = None, col: int | None = None, file: str = "hostile.awl") -> str:
    """Load ``src`` inside the bounds; it must be refused with one line; returns the reason."""
    return assert_one_line(bounded(load, src, file, expected=(StlError,)), file, line, col)


def loads(src: str) -> Station:
    """Load ``src`` inside the bounds; it must load."""
    station = bounded(load, src)
    assert isinstance(station, Station)
    return station


def run_emulator(path: Path, capsys) -> tuple[int, str]:
    """``python -m plc_emulator PATH`` in-process on free loopback ports: (exit code, stderr)."""
    code = emulator_main([str(path), "--udp-port", "0", "--easyip-port", "0", "--quiet", "--duration", "0.01"])
    return code, capsys.readouterr().err


# --- numbers of any length ---------------------------------------------------------------------
def test_cfm_followed_by_5000_digits_is_a_load_error_not_a_traceback(tmp_path, capsys):
    assert "out of range 0..99" in refused(CFM_5000_DIGITS, 2, 11)
    path = tmp_path / "cfm.awl"
    path.write_text(CFM_5000_DIGITS)
    code, err = run_emulator(path, capsys)
    assert code == 2 and err.startswith(f"error: {path}:2:11: ") and err.count("\n") == 1, err


def test_a_400_digit_timer_preselect_is_a_load_error(tmp_path):
    assert "timer preselect" in refused(PRESELECT_400_DIGITS, 2, 19)


def test_a_400_digit_timer_preselect_is_not_reported_as_a_socket_error(tmp_path):
    path = tmp_path / "preselect.awl"
    path.write_text(PRESELECT_400_DIGITS)
    proc = subprocess.run([sys.executable, "-m", "plc_emulator", str(path), "--udp-port", "0", "--easyip-port", "0",
                           "--quiet", "--duration", "0.01"], cwd=CODE_ROOT, capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith(f"error: {path}:2:19: timer preselect ") and proc.stderr.count("\n") == 1, \
        proc.stderr
    assert "socket" not in proc.stderr


@pytest.mark.parametrize("preselect", ["655.36s", "700s", "655360ms", "V65536"])
def test_a_timer_preselect_beyond_the_16_bit_tp_word_is_refused_not_wrapped(preselect):
    assert "out of range" in refused(f"STEP 0\n THEN SET T1 WITH {preselect}\n", 2, 19)


def test_the_longest_timer_preselect_loads():
    station = loads("STEP 0\n THEN SET T1 WITH 655.35s SET T2 WITH V65535 SET T3 WITH 655350ms\n")
    station.scan(0.0)
    assert [station.memory.word(f"TP{k}") for k in (1, 2, 3)] == [65535, 65535, 65535]


# each line is the second line of a program; {} is a literal of 400 or 5000 digits
LITERALS = [
    (" THEN LOAD V{} TO R1", 12), (" THEN LOAD R{} TO R1", 12), (" THEN LOAD FW{} TO R1", 12),
    (" THEN LOAD TP{} TO R1", 12), (" THEN LOAD FU{} TO R1", 12), (" THEN LOAD V1 TO OW{}", 18),
    (" THEN SET O1.{}", 11), (" THEN SET O{}.0", 11), (" THEN SET F{}.0", 11), (" IF I{}.0 THEN NOP", 5),
    (" THEN SET T{}", 11), (" THEN SET P{}", 11), (" THEN SET T1 WITH {}ms", 19), (" THEN SET T1 WITH {}.5s", 19),
    (" THEN CFM {}", 11), (" IF ( R1 = V{} ) THEN NOP", 12), (" THEN JMP TO {}", 14),
]


@pytest.mark.parametrize("digits", [400, 5000])
@pytest.mark.parametrize("template,col", LITERALS)
def test_a_numeric_literal_of_any_length_is_refused_by_what_its_operand_allows(template, col, digits):
    reason = refused("STEP 0\n" + template.format("9" * digits) + "\n", 2, col)
    assert "out of range" in reason or "no such step" in reason, reason


@pytest.mark.parametrize("digits", [400, 5000])
def test_a_long_step_or_program_number_is_refused(digits):
    assert "out of range 0..255" in refused(f"STEP {'9' * digits}\n THEN NOP\n", 1, 6)
    assert "out of range P0..P15" in refused(f"PROGRAM P{'9' * digits}\nSTEP 0\n THEN NOP\n", 1, 9)


# --- FST's step limit: STEP 0..255 ---------------------------------------------------------------
def test_step_numbers_run_0_to_255():
    loads("STEP 0\n THEN JMP TO 255\nSTEP 255\n THEN NOP\n")
    assert "STEP number 256 out of range 0..255" in refused("STEP 0\n THEN NOP\nSTEP 256\n THEN NOP\n", 3, 6)


def test_a_program_of_more_than_256_steps_is_refused_and_256_load():
    loads("STEP\n THEN NOP\n" * 256)
    reason = refused("STEP\n THEN NOP\n" * 257, 513, 1)
    assert "more than 256 steps" in reason


def test_the_reported_10_mb_program_of_115000_steps_is_refused_unread(tmp_path):
    step = 'STEP\n IF I1.0 AND N I1.1 THEN SET O1.0 LOAD R1 + V1 TO R1 " {:06d} padding to 90 bytes .....\n'
    path = tmp_path / "huge.awl"
    path.write_text("".join(step.format(k) for k in range(115_000)))
    assert path.stat().st_size > 10_000_000
    assert "larger than" in assert_one_line(bounded(load_file, path, expected=(StlError,)), str(path))


def test_a_file_of_1_mb_of_comments_is_refused(tmp_path):
    path = tmp_path / "padded.awl"
    path.write_text("STEP 0\n THEN NOP\n" + ('"' + "x" * 99 + "\n") * 10_000)
    assert "larger than" in assert_one_line(bounded(load_file, path, expected=(StlError,)), str(path))


def test_a_program_at_the_size_bound_loads_inside_the_time_and_memory_bounds(tmp_path):
    from plc_emulator.stl.limits import MAX_PROGRAM_BYTES, MAX_TOKENS
    # the costliest kind of program found: a LOAD writing bits (two lines of generated code each)
    body = "STEP 0\n THEN LOAD V1" + " TO O1.0" * ((MAX_TOKENS - 5) // 2) + "\n"
    padding = MAX_PROGRAM_BYTES - len(body)
    text = body + ('"' + "x" * 98 + "\n") * (padding // 100) + " " * (padding % 100)
    assert len(text) == MAX_PROGRAM_BYTES
    path = tmp_path / "at_bound.awl"
    path.write_text(text)
    assert isinstance(bounded(load_file, path), Station)
    path.write_text(text + " ")
    reason = assert_one_line(bounded(load_file, path, expected=(StlError,)), str(path), text.count("\n") + 1)
    assert f"larger than {MAX_PROGRAM_BYTES} bytes" in reason
    reason = refused(body.replace("\n", " TO O1.0 TO O1.0\n"), 2)
    assert f"longer than {MAX_TOKENS} words and symbols" in reason


# --- file encoding and nesting ---------------------------------------------------------------------
def test_a_non_utf8_file_names_the_line_and_column_of_the_bad_byte(tmp_path, capsys):
    path = tmp_path / "latin1.awl"
    path.write_bytes("STEP 0\n THEN SET O1.0 \" Stößel\n".encode("latin-1"))
    reason = assert_one_line(bounded(load_file, path, expected=(StlError,)), str(path), 2, 20)
    assert "not a UTF-8 text file" in reason
    code, err = run_emulator(path, capsys)
    assert code == 2 and err.startswith(f"error: {path}:2:20: ") and err.count("\n") == 1, err


def test_parentheses_nest_32_deep_and_no_deeper():
    cond, expr = " IF {}I1.0{} THEN NOP\n", " THEN LOAD {}V1{} TO R1\n"
    for line in (cond, expr):
        loads("STEP 0\n" + line.format("( " * 32, " )" * 32))
        reason = refused("STEP 0\n" + line.format("( " * 33, " )" * 33), 2, line.index("{") + 1 + 2 * 32)
        assert "nested too deeply" in reason


# --- the hil commands that take --program -------------------------------------------------------
@pytest.mark.parametrize("program,col", [(CFM_5000_DIGITS, 11), (PRESELECT_400_DIGITS, 19)])
@pytest.mark.parametrize("command", [["rig", "--udp-port", "0", "--easyip-port", "0", "--quiet", "--duration", "0.01"],
                                     ["lap", "synthetic", "--duration", "1"]], ids=["rig", "lap"])
def test_hil_commands_exit_2_naming_the_file_line_and_column(command, program, col, tmp_path, capsys):
    from hil.cli import main as hil_main
    path = tmp_path / "bad.awl"
    path.write_text(program)
    code = hil_main([*command, "--program", str(path), *(["--report", str(tmp_path)] if "lap" in command else [])])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith(f"hil: error: {path}:2:{col}: ") and err.count("\n") == 1, err


@pytest.mark.parametrize("depth", [300, 5000], ids=["syntax-error", "recursion"])
def test_a_program_object_too_deep_to_compile_names_the_step_it_is_in(depth):
    """The parser refuses nesting past 32; a program object built by other code (not parsed) that
    nests deeper still is refused by the compiler in one line naming the STEP's file and line, the
    first of two steps here (Python's parser limit gives a SyntaxError with its line, recursion a
    RecursionError without one)."""
    import dataclasses

    from plc_emulator.stl import ast
    from plc_emulator.stl.compiler import compile_programs
    prog = parse_source("STEP 0\n IF I1.0 THEN NOP\nSTEP 1\n THEN NOP\n", "deep.awl")[0]
    cond = prog.steps[0].sentences[0].cond
    for _ in range(depth):
        cond = ast.All((cond,)) if depth < 1000 else ast.Not(ast.All((cond,)))
    first = dataclasses.replace(prog.steps[0], sentences=[dataclasses.replace(prog.steps[0].sentences[0],
                                                                              cond=cond)])
    deep = dataclasses.replace(prog, steps=[first, prog.steps[1]])
    with pytest.raises(StlError) as exc:
        compile_programs([deep], {}, {})
    assert "nested too deeply" in str(exc.value)
    assert (exc.value.file, exc.value.line) == ("deep.awl", 1)
