"""`hil compare`: several runs side by side, failures first, differences to the first run."""
from __future__ import annotations

from hil.acceptance import TestResult
from hil.cli import main
from hil.report.writer import write_report


def _report(path, p95, loss=None):
    r = TestResult("live lap x", metadata={"faults": {"wire.loss": loss}} if loss else {})
    r.measure("frames.sent", 100, "1", informational=True)
    r.measure("a1.tracking_p95_mm", p95, "mm", None, 2.0, "README decision 'lap tracking'")
    write_report(r, None, path, kind="lap")
    return path


def test_two_runs_side_by_side_with_the_failure_first_and_the_difference(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "100")
    a, b = _report(tmp_path / "a", 1.5), _report(tmp_path / "b", 2.5, loss=0.2)
    assert main(["compare", str(a), str(b), "--out", str(tmp_path / "cmp")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("#1: PASS") and out[1].startswith("#2: FAIL") and "wire.loss=0.2" in out[1]
    rows = [line for line in out if line.startswith(("a1.", "frames."))]
    assert rows[0].startswith("a1.tracking_p95_mm") and rows[0].endswith("2.5! (+1)")   # FAIL first
    assert rows[1].split()[-1] == "100"                        # equal: no difference shown
    assert max(len(line) for line in out[2:]) <= 100          # the table; the run lines keep their paths
    page = (tmp_path / "cmp" / "index.html").read_text()
    assert (a / "index.html").resolve().as_uri() in page and "2.5! (+1)" in page


def test_a_missing_or_foreign_report_is_one_line(tmp_path, capsys):
    a = _report(tmp_path / "a", 1.0)
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "report.json").write_text("{\"schema\": \"other\"}")
    (tmp_path / "list").mkdir()
    (tmp_path / "list" / "report.json").write_text("[]")          # valid JSON, not a report
    for other in (tmp_path / "none", tmp_path / "junk", tmp_path / "list"):
        assert main(["compare", str(a), str(other), "--out", str(tmp_path / "cmp")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and str(other) in err


def _numbers(path, sent, p95, lag):
    r = TestResult("live lap x")
    r.measure("frames.sent", sent, "1", informational=True)
    r.measure("a1.tracking_p95_mm", p95, "mm", None, 2.0, "README decision 'lap tracking'")
    r.measure("a1.cmd_lag_s", lag, "s", informational=True)
    write_report(r, None, path, kind="lap")
    return path


def test_values_stay_apart_counts_print_whole_and_the_width_follows_columns(tmp_path, capsys, monkeypatch):
    """issue 24: '0.030040.02636 (-0.00368)' ran together, 12430 frames printed as 1.243e+04, and
    header lines were cut at 100 characters whatever COLUMNS said."""
    monkeypatch.setenv("COLUMNS", "200")
    a = _numbers(tmp_path / ("a" * 120), 12430, 0.03004, 0.10512)
    b = _numbers(tmp_path / "b", 12431, 0.02636, 0.1)
    assert main(["compare", str(a), str(b), "--out", str(tmp_path / "cmp")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert str(a) in out[0]                                     # the run line whole, past 100 characters
    row = {line.split()[0]: line for line in out[3:] if line[:1].isalpha()}
    assert row["a1.tracking_p95_mm"].split()[-3:] == ["0.03004", "0.02636", "(-0.00368)"]
    assert row["frames.sent"].split()[-3:] == ["12430", "12431", "(+1)"]
    assert "e+" not in "\n".join(out)
    monkeypatch.setenv("COLUMNS", "40")                         # too narrow for both: one run, and it says so
    main(["compare", str(a), str(b), "--out", str(tmp_path / "cmp")])
    narrow = capsys.readouterr().out
    assert "(1 more run(s) in the HTML comparison)" in narrow
