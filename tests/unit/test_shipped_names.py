"""Shipped files by name, as from the installed wheel (issue 24 item 3: `python -m plc_emulator
appendix_c` and `hil campaign example` said "cannot read" while `hil lap --program appendix_c` worked)."""
from __future__ import annotations

import pytest

import hil_fixtures


@pytest.mark.parametrize("resolve, name, folder, file", [
    (hil_fixtures.program, "appendix_c", "plc", "appendix_c.awl"),
    (hil_fixtures.program, "three_axis_failsafe.awl", "plc", "three_axis_failsafe.awl"),
    (hil_fixtures.campaign, "example", "campaigns", "example.yaml"),
    (hil_fixtures.tuning, "poor-2dof", "tuning", "poor-2dof.yaml"),
    (hil_fixtures.ensemble, "plausible", "ensembles", "plausible.yaml")])
def test_a_shipped_name_is_the_shipped_file(resolve, name, folder, file, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)                       # from anywhere, not only the checkout
    assert resolve(name) == hil_fixtures.path(folder, file) and resolve(name).is_file()


def test_a_file_of_that_name_here_wins_and_other_paths_are_as_given(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "example").write_text("mine\n")
    assert hil_fixtures.campaign("example").resolve() == (tmp_path / "example").resolve()
    assert str(hil_fixtures.campaign("sub/example")) == "sub/example"     # a path: never a shipped file
    assert str(hil_fixtures.program("no_such_program")) == "no_such_program"


def test_the_emulator_and_hil_campaign_take_shipped_names(tmp_path, monkeypatch, capsys):
    from hil.cli import build_parser
    from plc_emulator.__main__ import build_parser as emulator_parser
    monkeypatch.chdir(tmp_path)
    args = emulator_parser().parse_args(["appendix_c"])
    assert args.program == hil_fixtures.APPENDIX_C
    args = build_parser().parse_args(["campaign", "example", "--out", str(tmp_path / "out")])
    assert args.campaign == hil_fixtures.path("campaigns", "example.yaml")
    args = build_parser().parse_args(["tune", "example", "--out", str(tmp_path / "out")])
    assert args.tune == hil_fixtures.path("tuning", "example.yaml")


def test_a_directory_of_the_shipped_name_does_not_hide_the_file(tmp_path, monkeypatch):
    """`hil tune example --out example` made ./example; the resume must still find the shipped file."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "example").mkdir()
    assert hil_fixtures.tuning("example") == hil_fixtures.path("tuning", "example.yaml")
