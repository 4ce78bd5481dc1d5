"""The step-response acceptance through the sender path: frames -> wire -> PLC (Appendix C) -> axis."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from hil.acceptance.step import T_IN_S, run_step
from hil.report.writer import write_report

pytestmark = pytest.mark.hil


def _m(result, name):
    return next(m for m in result.measurements if m.name == name)


@pytest.mark.parametrize("axis", [1, 2, 3])
def test_step_10_to_70_through_frames_passes(axis, report_dir):
    run, result = run_step(axis, 10, 70)
    write_report(result, run.recording, report_dir(f"step-a{axis}-10-70"), kind="step")
    assert result.outcome == "PASS", [(m.name, m.value) for m in result.measurements if m.outcome == "FAIL"]
    a = f"a{axis}"
    assert T_IN_S[0] <= _m(result, f"{a}.time_in_band_s").value <= T_IN_S[1]   # seed 1.4 s +- 0.3 s
    assert -1.0 <= _m(result, f"{a}.final_error_mm").value < 0.0               # stops short, seed -0.8 mm
    # the frames really carried the step: the PLC wrote 100 x the stroke byte
    rec = run.recording
    words = rec[f"{a}.setpoint_word"]
    t_step = run.lap_start_s + 1.5     # run_step's default settle at the start stroke
    assert words[0] == 1100, "Appendix C's start-up setpoint, 11.00 mm"
    assert words[rec.t < t_step][-1] == 1000 and words[-1] == 7000


def test_reverse_step_settles_and_reports(report_dir):
    run, result = run_step(1, 70, 10)
    write_report(result, run.recording, report_dir("step-a1-70-10"), kind="step")
    assert abs(_m(result, "a1.final_error_mm").value) <= 1.0
    assert _m(result, "a1.tracking_max_mm").outcome == "INFO"   # the seed has no reverse-step figure


def test_step_test_command(repo, tmp_path):
    r = subprocess.run([sys.executable, "-m", "hil.cli", "step-test", "--axis", "1", "--report", str(tmp_path),
                        "--roll-limit-deg", "0.5"], cwd=repo, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "VERDICT: PASS" in r.stdout
    rep = json.loads((tmp_path / "report.json").read_text())
    assert rep["outcome"] == "PASS" and (tmp_path / "index.html").exists() and not rep["plots"]   # no PNG unless asked
    assert {"a1-stroke", "a1-error", "a1-motion"} <= set(rep["charts"])
    roll = next(m for m in rep["measurements"] if m["name"] == "body.roll_error_max_deg")
    assert roll["high"] == 0.5 and "--roll-limit-deg 0.5" in roll["source"]      # the stated angle
    for opts in (["--from", "70", "--to", "70"], ["--roll-limit-deg", "0"], ["--roll-limit-deg", "nan"]):
        bad = subprocess.run([sys.executable, "-m", "hil.cli", "step-test", *opts], cwd=repo,
                             capture_output=True, text=True, timeout=60)
        assert bad.returncode == 2 and "Traceback" not in bad.stderr, opts


def test_step_test_all_axes_runs_each_axis_with_its_own_report(repo, tmp_path):
    r = subprocess.run([sys.executable, "-m", "hil.cli", "step-test", "--axis", "all", "--report", str(tmp_path)],
                       cwd=repo, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    assert "step-test all: axis 1 PASS, axis 2 PASS, axis 3 PASS" in r.stdout
    for k in (1, 2, 3):
        rep = json.loads((tmp_path / f"axis{k}" / "report.json").read_text())
        assert rep["name"].endswith(f"axis {k}") and f"a{k}.time_in_band_s" in {m["name"] for m in rep["measurements"]}
        # the other axes are judged too (issue 19 item 5), named by their own axis, and the body
        partners = {m["name"].split(".")[0] for m in rep["measurements"]
                    if not m["name"].startswith((f"a{k}.", "valve."))}     # valve.*: the driven axes' air
        assert partners == ({"body"} if k == 1 else {"body"} | {f"a{j}" for j in (1, 2, 3) if j != k}), partners


@pytest.mark.parametrize("opts", [["--from", "200"], ["--to", "5"], ["--from", "0", "--to", "130"]])
def test_step_test_refuses_strokes_outside_the_program_window(opts, capsys):
    from hil.cli import main
    assert main(["step-test", *opts]) == 2
    err = capsys.readouterr().err
    assert "within 10..130 mm" in err and err.count("\n") == 1
