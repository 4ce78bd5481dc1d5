"""`--plots none` (issue 23 item 3): the report keeps its measurements, its recording and its page,
and draws no PNG; the verdict is the same as with the plots."""
from __future__ import annotations

import json

from hil.cli import main


def test_a_lap_without_plots_keeps_the_record_and_the_verdict(tmp_path, capsys):
    for plots in ("png", "none"):
        code = main(["lap", "synthetic", "--duration", "3", "--plots", plots, "--report", str(tmp_path / plots)])
        assert code in (0, 1), capsys.readouterr().err
    capsys.readouterr()
    with_png, without = tmp_path / "png", tmp_path / "none"
    assert sorted(p.name for p in with_png.glob("*.png")) and not list(without.glob("*.png"))
    for name in ("report.json", "recording.npz", "index.html"):
        assert (without / name).is_file(), name
    a, b = (json.loads((d / "report.json").read_text()) for d in (with_png, without))
    assert b["plots"] == [] and a["plots"]
    assert [(m["name"], m["outcome"]) for m in a["measurements"]] == [(m["name"], m["outcome"])
                                                                     for m in b["measurements"]]
    assert a["outcome"] == b["outcome"]
