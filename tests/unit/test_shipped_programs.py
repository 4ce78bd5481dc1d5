"""`--program` takes a file, or a shipped program by name, so an installed bench finds its programs."""
from __future__ import annotations

from pathlib import Path

import hil_fixtures


def test_a_shipped_program_by_name_with_or_without_awl():
    assert hil_fixtures.program("three_axis_failsafe") == hil_fixtures.THREE_AXIS_FAILSAFE
    assert hil_fixtures.program("appendix_c.awl") == hil_fixtures.APPENDIX_C
    assert hil_fixtures.program("three_axis").is_file()


def test_a_file_that_exists_wins_and_a_path_is_never_replaced(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "three_axis.awl").write_text("PROGRAM P0\nSTEP 0\n  THEN NOP\n")
    assert hil_fixtures.program("three_axis.awl") == Path("three_axis.awl")
    assert hil_fixtures.program("sub/appendix_c.awl") == Path("sub/appendix_c.awl")   # not the shipped one
    assert hil_fixtures.program("nosuch") == Path("nosuch")                           # its loader names it
