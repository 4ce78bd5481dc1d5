"""The campaign file: validated with one-line errors naming the key; expanded into cells with stable ids."""
from __future__ import annotations

import textwrap

import pytest

import hil_fixtures
from hil.campaign.spec import CampaignError, cell_id, load_campaign
from plc_emulator.input_error import InputError

BASE = """\
kind: lap
laps: [{lap: synthetic, duration: 6}, {lap: synthetic, duration: 8}]
cueing: [2dof, appendix-d]
loads: [empty, driver]
"""


def _write(tmp_path, text: str, name: str = "c.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_the_shipped_example_is_2_laps_x_2_cueing_modes_x_2_load_cases():
    c = load_campaign(hil_fixtures.path("campaigns", "example.yaml"))
    assert c.kind == "lap" and len(c.cells) == 8
    assert [a.name for a in c.varying] == ["lap", "cueing", "load"]
    assert len({cell.id for cell in c.cells}) == 8
    assert all(cell.argv[:2] == ("lap", "synthetic") for cell in c.cells)


@pytest.mark.parametrize("name, kind, cells", [("cmax_entries_lap.yaml", "lap", 6),
                                              ("cmax_entries_steps.yaml", "step", 18)])
def test_the_shipped_cmax_campaigns_sweep_six_settings(name, kind, cells):
    c = load_campaign(hil_fixtures.path("campaigns", name))
    assert c.kind == kind and len(c.cells) == cells and len({x.id for x in c.cells}) == cells
    assert next(a for a in c.axes if a.name == "cmax").labels[0] == "as_built"


def test_the_matrix_expands_in_file_order_into_hil_lap_command_lines(tmp_path):
    c = load_campaign(_write(tmp_path, BASE + "faults: {none: {}, lossy: {loss: 0.1, delay_ms: 5}}\nrepeats: 2\n"
                             "seed: 7\ncontrollers: [rig]\n"))
    assert len(c.cells) == 2 * 2 * 2 * 2 * 2
    first, last = c.cells[0], c.cells[-1]
    assert first.axes == {"lap": "synthetic 6s", "platform": "2dof", "cueing": "2dof", "load": "empty",
                          "control": "rig", "cmax": "as_built", "faults": "none", "repeat": "#1 seed 7"}
    assert last.axes["lap"] == "synthetic 8s" and last.axes["faults"] == "lossy" and last.axes["repeat"] == "#2 seed 8"
    argv = list(last.argv)
    assert argv[:2] == ["lap", "synthetic"] and argv[argv.index("--duration") + 1] == "8.0"
    assert argv[argv.index("--loss") + 1] == "0.1" and argv[argv.index("--delay-ms") + 1] == "5.0"
    assert argv[argv.index("--seed") + 1] == "8" and "--control" not in argv    # rig: the rig YAML's own
    assert argv[argv.index("--cueing") + 1] == "appendix-d" and argv[argv.index("--load") + 1] == "driver"
    # the command line parses as `hil lap` (the cell runs exactly this)
    from hil.cli import build_parser
    args = build_parser().parse_args([*argv, "--report", str(tmp_path / "r")])
    assert args.func.__name__ == "cmd_lap" and args.loss == 0.1 and args.duration == 8.0


def test_ids_are_stable_and_change_only_with_the_cells_parameters(tmp_path):
    a = load_campaign(_write(tmp_path, BASE, "a.yaml"))
    # same content, keys in another order, other comments and spelling: the same ids
    b = load_campaign(_write(tmp_path, "# comment\nloads: [empty, driver]\ncueing: [2dof, appendix-d]\n"
                             "laps: [{duration: 6.0, lap: synthetic}, {lap: synthetic, duration: 8}]\n", "b.yaml"))
    assert [c.id for c in a.cells] == [c.id for c in b.cells]
    # one more load case: the old cells keep their ids, the new ones are new
    c = load_campaign(_write(tmp_path, BASE.replace("[empty, driver]", "[empty]"), "c.yaml"))
    assert {x.id for x in c.cells} < {x.id for x in a.cells}
    assert a.cells[0].id == cell_id(a.cells[0].params)


def test_step_and_fidelity_campaigns(tmp_path):
    s = load_campaign(_write(tmp_path, "kind: step\nsteps: [{axis: 1}, {axis: 2, from: 20, to: 90}]\n"
                             "loads: [empty, driver]\ncontrollers: [cmax, platform]\n", "s.yaml"))
    assert len(s.cells) == 8 and s.cells[0].argv[:7] == ("step-test", "--axis", "1", "--from", "10", "--to", "70")
    f = load_campaign(_write(tmp_path, "kind: fidelity\nlaps: [synthetic]\nplatforms: ['3dof,2dof', [6dof]]\n",
                             "f.yaml"))
    assert [c.argv for c in f.cells] == [("fidelity", "synthetic", "--platforms", "3dof,2dof"),
                                         ("fidelity", "synthetic", "--platforms", "6dof")]
    # the physical limit as a column of a fidelity campaign (issue 22): --bound on every cell, other ids
    b = load_campaign(_write(tmp_path, "kind: fidelity\nlaps: [synthetic]\nplatforms: ['3dof,2dof']\nbound: true\n",
                             "b.yaml"))
    assert b.cells[0].argv == ("fidelity", "synthetic", "--platforms", "3dof,2dof", "--bound")
    assert b.cells[0].id != f.cells[0].id
    for text, words in (("bound: yes please\n", "must be true or false"), ("platforms: [6dof]\nbound: true\n", "6dof")):
        with pytest.raises(CampaignError, match=words):
            load_campaign(_write(tmp_path, "kind: fidelity\nlaps: [synthetic]\n" + text, "x.yaml"))


def test_cmax_settings_are_an_axis_of_hil_lap_and_step_test_command_lines(tmp_path):
    text = "cmax: {as_built: {}, heavy: {load_mass: 52, damping_factor: 140}}\n"
    lap = load_campaign(_write(tmp_path, BASE + text, "l.yaml"))
    plain = load_campaign(_write(tmp_path, BASE, "p.yaml"))
    assert len(lap.cells) == 2 * len(plain.cells) and [a.name for a in lap.varying][-1] == "cmax"
    built = [c for c in lap.cells if c.axes["cmax"] == "as_built"]
    # the rig as written: no entries in the parameters, so the ids of a campaign without the axis stay
    assert [c.id for c in built] == [c.id for c in plain.cells] and "--cmax" not in built[0].argv
    heavy = next(c for c in lap.cells if c.axes["cmax"] == "heavy")
    assert heavy.params["cmax"] == {"load_mass": 52.0, "damping_factor": 140.0}
    argv = list(heavy.argv)
    assert [argv[i + 1] for i, a in enumerate(argv) if a == "--cmax"] == ["load_mass=52.0", "damping_factor=140.0"]
    from hil.cli import build_parser
    from hil.rig.config import cmax_entries
    args = build_parser().parse_args([*argv, "--report", str(tmp_path / "r")])
    assert cmax_entries(args.cmax) == pytest.approx({"load_mass": 52.0, "damping_factor": 1.4})
    step = load_campaign(_write(tmp_path, "kind: step\n" + text, "s.yaml"))
    assert [c.argv[-2:] for c in step.cells] == [("--load", "empty"), ("--cmax", "damping_factor=140.0")]


def test_relative_files_are_relative_to_the_campaign_file(tmp_path):
    (tmp_path / "laps").mkdir()
    (tmp_path / "laps" / "mine.csv").write_text("t_s\n")
    c = load_campaign(_write(tmp_path, "laps: [laps/mine.csv]\nrig: " + str(hil_fixtures.RIG) + "\n"))
    assert c.cells[0].argv[1] == str((tmp_path / "laps" / "mine.csv").resolve())
    assert c.cells[0].params["lap"] == "laps/mine.csv" and c.cells[0].axes["lap"] == "mine"


@pytest.mark.parametrize("text, key, words", [
    ("laps: [synthetic]\nbogus: 1\n", "bogus", "unknown key"),
    ("kind: race\nlaps: [synthetic]\n", "kind", "one of lap, step, fidelity"),
    ("cueing: [2dof]\n", "laps", "missing"),
    ("laps: []\n", "laps", "at least one"),
    ("laps: [synthetic, synthetic]\n", "laps[1]", "repeats laps[0]"),
    ("laps: [{lap: synthetic, duration: -1}]\n", "laps[0].duration", "> 0"),
    ("laps: [{lap: synthetic, length: 3}]\n", "laps[0].length", "unknown key"),
    ("laps: [nowhere.csv]\n", "laps[0]", "no such file"),
    ("laps: [udp:20777]\n", "laps[0]", "live UDP"),
    ("laps: [synthetic]\ncueing: [nope]\n", "cueing[0]", "unknown mode 'nope'"),
    ("laps: [synthetic]\ncueing: [6dof]\n", "cueing[0]", "six legs"),
    ("laps: [synthetic]\nplots: jpg\n", "plots", "must be one of html, png, none"),
    ("laps: [synthetic]\nplatforms: [2dof, 3dof]\ncueing: [appendix-d, 3dof]\n", "cueing[1]",
     "'3dof' cues the 3dof platform, not 2dof (one of the campaign's platforms"),
    ("laps: [synthetic]\nloads: [heavy]\n", "loads[0]", "no load case 'heavy'"),
    ("laps: [synthetic]\ncontrollers: [pid]\n", "controllers[0]", "one of cmax, platform, rig"),
    ("laps: [synthetic]\nplatforms: [6dof]\n", "platforms[0]", "one of 2dof, 3dof"),
    ("laps: [synthetic]\nfaults: {lossy: {loss: 2}}\n", "faults.lossy.loss", "0..1"),
    ("laps: [synthetic]\nfaults: {x: {lose: 0.1}}\n", "faults.x.lose", "unknown fault"),
    ("laps: [synthetic]\nfaults: {x: {stall_ms: 100}}\n", "faults.x", "stall_ms needs stall_at"),
    ("laps: [synthetic]\nfaults: {x: {encoder_axis: 4, encoder_fault_at: 1}}\n", "faults.x.encoder_axis", "1..3"),
    ("laps: [synthetic]\nfaults: {x: {seed: 3}}\n", "faults.x.seed", "the campaign's seed"),
    ("laps: [synthetic]\nfaults: {}\n", "faults", "at least one"),
    ("laps: [synthetic]\nrepeats: 0\n", "repeats", "1..1000"),
    ("laps: [synthetic]\nseed: -1\n", "seed", "integer"),
    ("laps: [synthetic]\nrig: missing.yaml\n", "rig", "no such file"),
    ("kind: step\nsteps: [{axis: 1, from: 5}]\n", "steps[0].from", "10..130"),
    ("kind: step\nsteps: [{axis: 1, from: 70}]\n", "steps[0]", "two different strokes"),
    ("kind: step\ncueing: [2dof]\n", "cueing", "not used by kind 'step'"),
    ("kind: fidelity\nlaps: [{lap: synthetic, duration: 5}]\n", "laps[0].duration", "whole lap"),
    ("kind: fidelity\nlaps: [synthetic]\nplatforms: ['3dof,9dof']\n", "platforms[0]", "platforms from"),
    ("laps: [synthetic]\nkey_measurements: 3\n", "key_measurements", "list of measurement names"),
    ("- just a list\n", "<file>", "must be a mapping"),
    ("laps: [synthetic]\ncmax: {heavy: {mass: 52}}\n", "cmax.heavy.mass", "unknown CMAX entry"),
    ("laps: [synthetic]\ncmax: {x: {gain_factor: 5}}\n", "cmax.x.gain_factor", "10..1000"),
    ("laps: [synthetic]\ncmax: {x: {load_mass: 120}}\n", "cmax.x", "the cylinder holds 935 N"),
    ("laps: [synthetic]\ncmax: {}\n", "cmax", "at least one"),
    ("laps: [synthetic]\ncmax: {a: {load_mass: 52}, b: {load_mass: 52.0}}\n", "cmax.b", "the same entries as cmax.a"),
    ("laps: [synthetic]\ncmax: {x: {fitting_angle: 0}}\n", "cmax.x.fitting_angle", "unknown CMAX entry"),
    ("kind: step\ncmax: {x: {supply_parameter: 2}}\n", "cmax.x.supply_parameter", "3..10"),
])
def test_a_bad_campaign_is_one_line_naming_file_and_key(tmp_path, text, key, words):
    p = _write(tmp_path, text)
    with pytest.raises(CampaignError) as e:
        load_campaign(p)
    msg = str(e.value)
    assert isinstance(e.value, InputError) and "\n" not in msg
    assert msg.startswith(f"{p}: key {key!r}: ") and words in msg, msg


def test_a_yaml_error_names_file_line_and_column(tmp_path):
    p = _write(tmp_path, "laps: [synthetic\n")
    with pytest.raises(InputError) as e:
        load_campaign(p)
    assert str(e.value).startswith(f"{p}:") and "not valid YAML" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(InputError, match="cannot read"):
        load_campaign(tmp_path / "none.yaml")


def test_the_missing_shared_lap_is_refused_up_front(tmp_path, monkeypatch):
    monkeypatch.setenv("HIL_TELEMETRY_DIR", str(tmp_path / "nowhere"))
    with pytest.raises(CampaignError, match="laps\\[0\\].*shared telemetry"):
        load_campaign(_write(tmp_path, "laps: [dr2]\n"))
    c = load_campaign(_write(tmp_path, "laps: [default]\n"))       # 'default' is what it names here: synthetic
    assert c.cells[0].params["lap"] == "synthetic"


def test_a_shipped_program_by_name_and_a_missing_one(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("laps: [synthetic]\nplatforms: [3dof]\nprogram: three_axis_failsafe\n")
    task = load_campaign(f).cells[0].task()
    i = task["argv"].index("--program")
    assert task["argv"][i + 1] == str(hil_fixtures.THREE_AXIS_FAILSAFE.resolve())
    f.write_text("laps: [synthetic]\nprogram: nosuch.awl\n")
    with pytest.raises(CampaignError, match="program.*no such file"):
        load_campaign(f)


def test_plots_none_runs_each_cell_without_pngs_and_keeps_the_cell_ids(tmp_path):
    """`plots: none` (issue 23 item 3): each cell's command gets --plots none; the ids do not change,
    so a campaign resumes across it."""
    a = load_campaign(_write(tmp_path, "laps: [synthetic]\nloads: [empty, driver]\n"))
    b = load_campaign(_write(tmp_path, "laps: [synthetic]\nloads: [empty, driver]\nplots: none\n"))
    assert [c.id for c in a.cells] == [c.id for c in b.cells]
    assert all(c.argv[-2:] == ("--plots", "none") for c in b.cells)
    assert all("--plots" not in c.argv for c in a.cells)


def test_an_ensemble_makes_a_cell_per_variant_batched_only_without_faults(tmp_path):
    (tmp_path / "e.yaml").write_text("schema: ensemble/1\nvariants: 3\nvary:\n"
                                     "  axis.supply_pressure: {uniform: [2.8, 3.2], unit: bar, source: test}\n")
    c = load_campaign(_write(tmp_path, BASE + "faults: {none: {}, lossy: {loss: 0.1}}\nensemble: e.yaml\n"))
    plain = load_campaign(_write(tmp_path, BASE + "faults: {none: {}, lossy: {loss: 0.1}}\n"))
    assert len(c.cells) == 3 * len(plain.cells) and c.axes[-1].labels == ("v0", "v1", "v2")
    assert "variant" not in plain.cells[0].axes                       # without the key, the cells as before
    first = c.cells[0]
    argv = list(first.argv)
    assert argv[argv.index("--variant") + 1] == "0" and argv[argv.index("--ensemble") + 1] == str(tmp_path / "e.yaml")
    from hil.cli import build_parser
    args = build_parser().parse_args([*argv, "--report", str(tmp_path / "r")])
    assert args.variant == 0 and args.func.__name__ == "cmd_lap"
    # the variants of a fault-free lap share a batch key, one for each other combination; a faulted lap runs alone
    none = [x for x in c.cells if x.axes["faults"] == "none"]
    assert all(x.batch is not None for x in none) and len({x.batch for x in none}) == len(none) // 3
    assert all(x.batch is None for x in c.cells if x.axes["faults"] == "lossy")
    # the ids are stable for the same ensemble file and follow its content
    f = _write(tmp_path, BASE + "faults: {none: {}, lossy: {loss: 0.1}}\nensemble: e.yaml\n", "d.yaml")
    assert [x.id for x in load_campaign(f).cells] == [x.id for x in c.cells]
    (tmp_path / "e.yaml").write_text((tmp_path / "e.yaml").read_text().replace("variants: 3", "variants: 3\nseed: 9"))
    assert not {x.id for x in load_campaign(f).cells} & {x.id for x in c.cells}


def test_a_bad_ensemble_is_one_line_naming_the_campaign_key(tmp_path):
    with pytest.raises(CampaignError, match=r"ensemble.*no such file"):
        load_campaign(_write(tmp_path, BASE + "ensemble: missing.yaml\n"))
    (tmp_path / "e.yaml").write_text("schema: ensemble/1\nvary:\n"
                                     "  axis.nope: {uniform: [1, 2], unit: bar, source: x}\n")
    with pytest.raises(CampaignError, match=r"ensemble.*axis.nope"):
        load_campaign(_write(tmp_path, BASE + "ensemble: e.yaml\n"))



def test_a_short_lap_name_whose_shared_file_is_absent_is_one_line_in_campaign_and_tune_files(tmp_path, monkeypatch):
    from hil.tuning.spec import TuneError, load_tune
    monkeypatch.setenv("HIL_TELEMETRY_DIR", str(tmp_path / "none"))
    with pytest.raises(CampaignError, match="laps\\[0\\].*'dr2-default': the shared telemetry is not at"):
        load_campaign(_write(tmp_path, "kind: fidelity\nlaps: [dr2-default]\n", "c.yaml"))
    (tmp_path / "t.yaml").write_text("cueing: 2dof\ntraining: [dr2]\nvalidation: [synthetic]\n")
    with pytest.raises(TuneError, match="training\\[0\\].*'dr2': the shared telemetry is not at"):
        load_tune(tmp_path / "t.yaml")
