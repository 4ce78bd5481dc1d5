"""Acceptance-suite plumbing: reports under build/hil/, and the verdict tables printed at the end."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

BUILD = Path(__file__).resolve().parents[2] / "build" / "hil"
_written: list[tuple[Path, str]] = []


@pytest.fixture
def report_dir():
    """A function giving build/hil/<name>/ for a report; the verdict is printed after the run.

    ``expect="FAIL"`` marks a run whose FAIL verdict the test asserts (the rear-pair instability,
    a frozen platform, a tripped PLC watch): the summary labels it expected, so a green suite
    does not look red.
    """
    def make(name: str, expect: str = "PASS") -> Path:
        d = BUILD / name
        d.mkdir(parents=True, exist_ok=True)
        _written.append((d, expect))
        return d
    return make


def pytest_terminal_summary(terminalreporter):
    """The verdict of every report this run wrote: its whole table when pytest runs verbose (-v), when
    a test failed, or when a verdict is not the one its test expects; else one line each, so a green
    `make test` does not bury pytest's summary under a thousand lines of tables (issue 24)."""
    from hil.acceptance import TestResult, render_table
    whole = terminalreporter.config.option.verbose > 0 or bool(terminalreporter.stats.get("failed"))
    quiet: list[str] = []
    shown = set()
    for d, expect in _written:
        f = d / "report.json"
        if f in shown or not f.exists():
            continue
        shown.add(f)
        try:
            result = TestResult.from_dict(json.loads(f.read_text()))
        except (ValueError, KeyError) as exc:
            terminalreporter.write_line(f"{f}: unreadable report ({exc})")
            continue
        label = " (expected FAIL: the test asserts it)" if expect == "FAIL" and result.outcome == "FAIL" else ""
        where = d.relative_to(BUILD.parent.parent)
        if not whole and result.outcome in (expect, "PASS"):
            c = result.counts()
            quiet.append(f"{result.outcome:4s}  {where}  ({c['PASS']} pass, {c['FAIL']} fail){label}")
            continue
        terminalreporter.write_sep("-", f"verdict: {where}{label}")
        for line in render_table(result).splitlines():
            terminalreporter.write_line(line)
        for line in result.metadata.get("findings", []):
            terminalreporter.write_line(f"finding: {line}")
    if quiet:
        terminalreporter.write_sep("-", f"{len(quiet)} reports as their tests expect (pytest -v prints each table; "
                                        "the reports are under build/hil/)")
        for line in quiet:
            terminalreporter.write_line(line)
