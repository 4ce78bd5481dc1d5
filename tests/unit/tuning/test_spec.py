"""The tuning file: the shipped example loads; every bad file gets one line naming the file and the
key, and `hil tune` exits 2 with it (README "Bad input")."""
from __future__ import annotations

import pytest

import hil_fixtures
from hil.cli import main
from hil.tuning.washout_params import PARAMS
from hil.tuning.spec import DEFAULT_BATCH, TuneError, load_tune

EXAMPLE = hil_fixtures.path("tuning", "example.yaml")
GOOD = """\
cueing: 2dof
training: [{lap: synthetic, duration: 20}]
validation: [manoeuvre:braking]
"""


def _file(tmp_path, text: str):
    p = tmp_path / "tune.yaml"
    p.write_text(text)
    return p


@pytest.mark.parametrize("platform", ["3dof", "2dof"])
def test_the_baseline_files_tune_the_shipped_baselines_box_weights_and_budget(platform, dr2_npz):
    from hil.perception.fidelity import FALSE_CUE_BUDGET
    from hil.telemetry.lap_names import named_lap
    from hil.tuning.driver import start_params
    if not named_lap("dr2-default").exists():
        pytest.skip(f"the second DR2 run is not at {named_lap('dr2-default')}")
    spec = load_tune(hil_fixtures.path("tuning", f"baseline-{platform}.yaml"))
    assert spec.platform == platform and spec.parameters == PARAMS[platform]
    assert [(x.label, x.weight) for x in spec.training] == [("dr2", 4.0)] + [
        (f"manoeuvre:{m}", 1.0) for m in ("braking", "lane-change", "slalom", "bumps")]
    assert [x.label for x in spec.validation] == ["dr2-default"] and spec.false_cue_budget == FALSE_CUE_BUDGET
    assert spec.cueing == str(hil_fixtures.path("tuning", f"earlier-{platform}-baseline.yaml"))
    start = start_params(spec)          # the shipped baseline lies inside the box: trial 0 is it, unclipped
    from hil.tuning.washout_params import params_of
    assert start == params_of(spec.start_config, [n for n, _, _ in spec.parameters])


def test_the_example_loads_with_separate_training_and_validation_laps():
    spec = load_tune(EXAMPLE)
    assert spec.name == "example" and spec.platform == "2dof" and spec.trials == 24
    assert [x.label for x in spec.training] == ["synthetic 40s", "manoeuvre:braking"]
    assert [x.label for x in spec.validation] == ["manoeuvre:bumps"]
    assert spec.training[0].argv() == ["synthetic", "--duration", "40.0"]
    assert spec.cueing.endswith("poor-2dof.yaml") and spec.start_config.scale_f[0] == 0.01
    assert ("trans_zeta", 0.5, 2.0) in spec.parameters


def test_defaults_are_the_baseline_tuners_box(tmp_path):
    spec = load_tune(_file(tmp_path, GOOD))
    assert spec.name == "tune" and spec.parameters == PARAMS["2dof"] and spec.batch == DEFAULT_BATCH
    assert spec.search_key() == load_tune(_file(tmp_path, GOOD + "trials: 99\nseed: 5\n")).search_key()
    assert spec.search_key() != load_tune(_file(tmp_path, GOOD + "parameters: {scale_fx: [0, 0.3]}\n")).search_key()


@pytest.mark.parametrize("text, key, words", [
    (GOOD + "budget: 3\n", "budget", "unknown key"),
    (GOOD.replace("cueing: 2dof", "cueing: mpc"), "cueing", "not a classical washout"),
    (GOOD.replace("cueing: 2dof", "cueing: nothere.yaml"), "cueing", "no such file"),
    (GOOD.replace("cueing: 2dof\n", ""), "cueing", "missing"),
    (GOOD + "platform: 3dof\n", "platform", "is for platform 2dof"),
    (GOOD + "parameters: {scale_fq: [0, 1]}\n", "parameters.scale_fq", "not a tunable parameter"),
    (GOOD + "parameters: {scale_fx: [0.3, 0.1]}\n", "parameters.scale_fx", "low must be below high"),
    (GOOD + "parameters: {scale_fx: [0, 1000]}\n", "parameters.scale_fx[1]", "must be a number 0..100"),
    (GOOD + "parameters: {scale_fy: [0, 1]}\n", "parameters.scale_fy", "no sway or roll"),
    (GOOD + "trials: 0\n", "trials", "integer 1..10000"),
    (GOOD + "batch: 1.5\n", "batch", "integer"),
    (GOOD.replace("[manoeuvre:braking]", "[{lap: synthetic, duration: 20}]"), "validation[0]", "must be separate"),
    (GOOD.replace("[manoeuvre:braking]", "[manoeuvre:drifting]"), "validation[0]", "no manoeuvre"),
    (GOOD.replace("validation: [manoeuvre:braking]\n", ""), "validation", "missing"),
    (GOOD.replace("duration: 20", "duration: -1"), "training[0].duration", "must be a number > 0"),
    (GOOD.replace("duration: 20", "duration: 20, weight: 0"), "training[0].weight", "must be a number > 0"),
    (GOOD + "false_cue_budget: 1.5\n", "false_cue_budget", "1"),
    ("- a list\n", "<file>", "must be a mapping"),
])
def test_a_bad_file_is_one_line_naming_the_file_and_the_key(tmp_path, capsys, text, key, words):
    p = _file(tmp_path, text)
    with pytest.raises(TuneError) as exc:
        load_tune(p)
    msg = str(exc.value)
    assert msg.startswith(f"{p}: key {key!r}: ") and words in msg and "\n" not in msg
    assert main(["tune", str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"hil: error: {msg}"]
    assert not (tmp_path / "out" / "tune.sqlite").exists()


def test_a_file_that_is_not_yaml_names_its_line(tmp_path, capsys):
    p = _file(tmp_path, "cueing: [2dof\n")
    assert main(["tune", str(p), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"hil: error: {p}:") and "\n" not in err


def test_a_training_file_that_is_not_telemetry_is_refused_before_the_study(tmp_path, capsys):
    """Issue 26 item 10: it was accepted, then every trial ran as a failure."""
    notlap = tmp_path / "notes.csv"
    notlap.write_text("this,is\nnot,telemetry\n")
    p = _file(tmp_path, GOOD.replace("[{lap: synthetic, duration: 20}]", f"[{notlap}]"))
    with pytest.raises(TuneError, match=r"key 'training\[0\]': not a lap: .*notes\.csv"):
        load_tune(p)
    assert main(["tune", str(p), "--out", str(tmp_path / "out")]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "out" / "tune.sqlite").exists()
