"""The campaign database: one row per cell, written in one transaction, never twice."""
from __future__ import annotations

import sqlite3

import pytest

from hil.campaign.spec import load_campaign
from hil.campaign.store import DB_NAME, Store


@pytest.fixture
def campaign(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("laps: [synthetic]\nloads: [empty, driver]\nfaults: {none: {}, lossy: {loss: 0.1}}\n")
    return load_campaign(p)


def _summary(outcome="PASS", **kw):
    s = {"outcome": outcome, "exit_code": 0 if outcome == "PASS" else 1, "wall_s": 1.5, "version": "9.9",
         "report": "runs/x/index.html", "command": "hil lap synthetic", "worker": "tcp://w", "pid": 42,
         "measurements": [
             {"name": "a1.tracking_p95_mm", "value": 0.8, "units": "mm", "low": None, "high": 2.0,
              "outcome": "PASS", "source": "README decision 'lap tracking'"},
             {"name": "frames.sent", "value": None, "value_repr": "nan", "units": "1", "low": None, "high": None,
              "outcome": "FAIL", "source": ""}]}
    s.update(kw)
    return s


def test_a_row_has_the_parameters_outcome_measurements_wall_time_report_and_version(tmp_path, campaign):
    cell = campaign.cells[3]
    with Store(tmp_path) as store:
        session = store.start_session(campaign, "local", 2, 4, "9.9")
        assert store.insert(cell, _summary("FAIL"), session)
    conn = sqlite3.connect(tmp_path / DB_NAME)
    conn.row_factory = sqlite3.Row
    (row,) = conn.execute("SELECT * FROM runs").fetchall()
    assert row["cell_id"] == cell.id and row["outcome"] == "FAIL" and row["wall_s"] == 1.5
    assert (row["lap"], row["load_case"], row["faults"], row["seed"]) == ("synthetic", "driver", "lossy", 0)
    assert row["version"] == "9.9" and row["report"] == "runs/x/index.html" and row["session"] == session
    assert (row["n_pass"], row["n_fail"], row["n_info"]) == (1, 1, 0)
    ms = conn.execute("SELECT name, value, units, low, high, outcome FROM measurements ORDER BY seq").fetchall()
    assert [tuple(m) for m in ms] == [("a1.tracking_p95_mm", 0.8, "mm", None, 2.0, "PASS"),
                                      ("frames.sent", None, "1", None, None, "FAIL")]


def test_a_cell_is_recorded_once(tmp_path, campaign):
    cell = campaign.cells[0]
    with Store(tmp_path) as store:
        assert store.insert(cell, _summary(), None)
        assert not store.insert(cell, _summary("FAIL"), None)      # the first row stays
        assert store.rows()[cell.id]["outcome"] == "PASS" and store.done_ids() == {cell.id}
    with Store(tmp_path) as again:                                   # and it persists
        assert again.done_ids() == {cell.id}


def test_a_failed_insert_leaves_nothing(tmp_path, campaign):
    cell = campaign.cells[0]
    bad = _summary()
    bad["measurements"] = bad["measurements"] + [dict(bad["measurements"][0])]   # a duplicate name: refused
    with Store(tmp_path) as store:
        with pytest.raises(sqlite3.IntegrityError):
            store.insert(cell, bad, None)
        assert store.done_ids() == set()
        assert store.conn.execute("SELECT count(*) FROM measurements").fetchone()[0] == 0
        with pytest.raises(ValueError):
            store.insert(cell, _summary("MAYBE"), None)


def test_an_error_row_keeps_its_message(tmp_path, campaign):
    with Store(tmp_path) as store:
        store.insert(campaign.cells[1], _summary("ERROR", error="worker died: KilledWorker", measurements=[],
                                                 report=None, exit_code=None), None)
        row = store.rows()[campaign.cells[1].id]
    assert row["outcome"] == "ERROR" and row["error"] == "worker died: KilledWorker" and row["measurements"] == []


def test_forgetting_errors_deletes_only_the_error_rows_asked_for(tmp_path, campaign):
    """`--retry-errors`: the ERROR rows of the given cells go (with their measurements), a PASS row and
    an ERROR row not asked for stay."""
    a, b, c = campaign.cells[:3]
    with Store(tmp_path) as store:
        store.insert(a, _summary("ERROR", error="x", measurements=[], report=None, exit_code=None), None)
        store.insert(b, _summary("ERROR", error="y", measurements=[], report=None, exit_code=None), None)
        store.insert(c, _summary("PASS"), None)
        assert store.forget_errors([a.id, c.id]) == 1
        assert store.done_ids() == {b.id, c.id}
        assert store.forget_errors([a.id]) == 0


def test_outcome_counts_compare_strings_by_value(tmp_path, campaign):
    """Measurements decoded from JSON (a worker's report) carry strings equal to, not the same objects
    as, the store's own "PASS" / "FAIL" / "INFO"."""
    base = _summary()["measurements"][0]
    names = ["".join(["PA", "SS"]), "".join(["FA", "IL"]), "".join(["IN", "FO"]), "".join(["IN", "FO"])]
    ms = [dict(base, outcome=o, name=f"m{k}") for k, o in enumerate(names)]
    with Store(tmp_path) as store:
        store.insert(campaign.cells[0], _summary("FAIL", measurements=ms), None)
        row = store.rows()[campaign.cells[0].id]
    assert (row["n_pass"], row["n_fail"], row["n_info"]) == (1, 1, 2)


def test_sessions_are_counted(tmp_path, campaign):
    with Store(tmp_path) as store:
        s1 = store.start_session(campaign, "local", None, 4, "1")
        store.end_session(s1, "finished", 4)
        s2 = store.start_session(campaign, "tcp://x:8786", 8, 0, "1")
        (a, b) = store.sessions()
    assert (a["session"], a["end_state"], a["recorded"], a["cells"]) == (s1, "finished", 4, 4)
    assert b["session"] == s2 and b["finished_at"] is None and b["scheduler"] == "tcp://x:8786"


def test_a_session_killed_before_its_end_still_shows_the_rows_it_wrote(tmp_path, campaign):
    """Issue 26 item 10: `recorded` was written only at the session's end (0 after a kill)."""
    with Store(tmp_path) as store:
        s = store.start_session(campaign, "local", None, 4, "1")
        for cell in campaign.cells[:3]:
            assert store.insert(cell, _summary(), s)
        assert not store.insert(campaign.cells[0], _summary(), s)     # a second row for a cell: not counted
    with Store(tmp_path) as store:                                       # the driver died: no end_session
        (row,) = store.sessions()
    assert row["recorded"] == 3 and row["finished_at"] is None


def test_params_are_stored_as_sorted_json_and_a_nan_value_is_refused(tmp_path, campaign):
    # found by make mutate: the key order of the stored parameters and the refusal of NaN (not JSON;
    # a measurement without a value carries None and value_repr) were pinned by no test
    import json
    cell = campaign.cells[0]
    nan = _summary()
    nan["measurements"] = [dict(nan["measurements"][0], value=float("nan"))]
    with Store(tmp_path) as store:
        with pytest.raises(ValueError):
            store.insert(cell, nan, None)
        assert store.done_ids() == set()
        assert store.insert(cell, _summary(), None)
        text = store.conn.execute("SELECT params FROM runs").fetchone()[0]
    assert text == json.dumps(json.loads(text), sort_keys=True) and list(json.loads(text)) == sorted(cell.params)


def test_a_step_cell_row_says_which_step(tmp_path):
    # found by make mutate: the step column of a step cell was never read back
    p = tmp_path / "s.yaml"
    p.write_text("kind: step\nsteps: [{axis: 2, from: 10, to: 70}]\n")
    cell = load_campaign(p).cells[0]
    with Store(tmp_path) as store:
        store.insert(cell, _summary(), None)
        row = store.conn.execute("SELECT step, lap FROM runs").fetchone()
    assert tuple(row) == ("axis 2: 10->70 mm", None)
