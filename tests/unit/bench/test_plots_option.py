"""`--plots html|png|none` (issue 23 item 3): the page's charts by default, PNGs only when asked,
neither with none; the report keeps its measurements, its recording and its page, and the verdict is
the same whatever is drawn."""
from __future__ import annotations

import json

from hil.cli import main


def test_a_lap_without_plots_keeps_the_record_and_the_verdict(tmp_path, capsys):
    for plots in ("png", "none", None):
        args = ["--plots", plots] if plots else []
        code = main(["lap", "synthetic", "--duration", "3", *args, "--report", str(tmp_path / str(plots))])
        assert code in (0, 1), capsys.readouterr().err
    capsys.readouterr()
    with_png, without, default = tmp_path / "png", tmp_path / "none", tmp_path / "None"
    assert sorted(p.name for p in with_png.glob("*.png")) and not list(without.glob("*.png"))
    assert not list(default.glob("*.png"))
    charts = [json.loads((d / "report.json").read_text()).get("charts") for d in (with_png, without, default)]
    assert charts[0] == charts[2] and "a1-stroke" in charts[0] and charts[1] is None
    assert 'id="hil-charts-data"' in (default / "index.html").read_text()
    assert 'id="hil-charts-data"' not in (without / "index.html").read_text()
    for name in ("report.json", "recording.npz", "index.html"):
        assert (without / name).is_file(), name
    a, b = (json.loads((d / "report.json").read_text()) for d in (with_png, without))
    assert b["plots"] == [] and a["plots"]
    assert [(m["name"], m["outcome"]) for m in a["measurements"]] == [(m["name"], m["outcome"])
                                                                     for m in b["measurements"]]
    assert a["outcome"] == b["outcome"]
