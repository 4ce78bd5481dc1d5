"""`hil lap default` says why it runs the synthetic lap when the recorded one is not there (issue 24)."""
from __future__ import annotations

from hil.cli import main


def test_default_without_the_recorded_lap_says_where_it_looked(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("HIL_TELEMETRY_DIR", str(tmp_path / "nothing-here"))
    code = main(["lap", "default", "--duration", "1", "--plots", "none", "--report", str(tmp_path / "r")])
    assert code in (0, 1)
    err = capsys.readouterr().err
    note = [ln for ln in err.splitlines() if ln.startswith("hil: lap default:")]
    assert len(note) == 1 and "running the synthetic lap" in note[0] and "nothing-here" in note[0], err
    assert '"lap": "synthetic"' in (tmp_path / "r" / "report.json").read_text()
