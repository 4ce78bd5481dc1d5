"""The tuning report a user reads (issue 24 item 3: index.html showed literal backticks and a Python
dict, and a chosen trial worse on the validation laps than the start was not flagged)."""
from __future__ import annotations

import json

from hil.cli import main
from hil.tuning.report import _html, render_markdown, render_terminal, worse_on_validation


def test_the_page_marks_up_code_and_bold_and_names_the_channels_and_budget(tmp_path, capsys):
    f = tmp_path / "tune.yaml"
    f.write_text("cueing: 2dof\nplatform: 2dof\ntraining: [manoeuvre:braking]\nvalidation: [manoeuvre:bumps]\n"
                 "trials: 2\nbatch: 2\nseed: 3\nstartup_trials: 2\n")
    assert main(["tune", str(f), "--out", str(tmp_path / "out"), "--workers", "1"]) in (0, 1)
    capsys.readouterr()
    page = (tmp_path / "out" / "index.html").read_text()
    assert "`" not in page and "**" not in page and "{'" not in page
    assert "start configuration <code>2dof</code>" in page and "<code>tuned.yaml</code> read back" in page
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    said = render_markdown(summary).split("over the channels ", 1)[1].split(" (", 1)[0]
    assert said == "fx, fz, wy" and "false-cue share at most 0.05 on every lap" in render_markdown(summary)


def _summary(start_val: float, chosen_val: float | None) -> dict:
    brief = {"score": 0.5, "workspace": 0.1, "violation_samples": 0, "laps": {}}
    s = {"study": "t", "platform": "2dof", "file": "t.yaml", "start_cueing": "2dof",
         "trials": {"complete": 2, "feasible": 2, "failed": 0, "interrupted": 0, "budget": 2},
         "score": {"channels": ["fx"], "false_cue_budget": 0.05},
         "start": {"training": brief, "validation": {**brief, "score": start_val}, "params": {}},
         "chosen": None, "pareto": [], "parameters": [], "failures": []}
    if chosen_val is not None:
        s["chosen"] = {"number": 1, "training": brief, "validation": {**brief, "score": chosen_val},
                       "yaml": "out/tuned.yaml", "yaml_training": brief, "params": {}}
    return s


def test_a_chosen_trial_worse_on_validation_than_the_start_is_flagged(tmp_path):
    worse, better = _summary(0.70, 0.79), _summary(0.70, 0.65)
    assert worse_on_validation(worse) and not worse_on_validation(better)
    assert not worse_on_validation(_summary(0.70, None))
    assert "**Worse on the validation laps than the start** (0.79" in render_markdown(worse)
    assert "WARNING: worse on the validation laps than the start (0.79" in render_terminal(worse, tmp_path)
    assert "Worse on the validation" not in render_markdown(better)
    assert "<strong>Worse on the validation laps than the start</strong>" in _html(worse)
