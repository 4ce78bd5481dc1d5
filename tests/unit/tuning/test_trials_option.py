"""`hil tune --trials N`: the budget from the command line instead of the file's (issue 24 item 3)."""
from __future__ import annotations

import json

import pytest

from hil.cli import main


@pytest.mark.parametrize("value, words", [("0", "0 trials: must be within 1..10000"),
                                          ("10001", "10001 trials: must be within 1..10000"),
                                          ("two", "'two' is not a whole number of trials")])
def test_a_bad_budget_is_one_line(value, words, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["tune", "example", "--out", str(tmp_path), "--trials", value])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and words in err and "usage: hil tune" in err


def test_the_option_replaces_the_files_budget(tmp_path, capsys):
    f = tmp_path / "tune.yaml"
    f.write_text("cueing: 2dof\nplatform: 2dof\ntraining: [manoeuvre:braking]\nvalidation: [manoeuvre:bumps]\n"
                 "trials: 24\nbatch: 2\nseed: 3\nstartup_trials: 2\n")
    code = main(["tune", str(f), "--out", str(tmp_path / "out"), "--workers", "1", "--trials", "2"])
    assert code in (0, 1), capsys.readouterr().err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["trials"]["complete"] + summary["trials"]["failed"] == 2
