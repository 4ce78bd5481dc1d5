"""Recorder: declared channels, strict appends, exact save/load round trip."""
from __future__ import annotations

import json

import numpy as np
import pytest

from hil.bench.recorder import Recorder, RecordingError, bench_channels


def _small() -> Recorder:
    return Recorder({"t_s": "s", "a1.nominal_mm": "mm", "a1.actual_mm": "mm"}, capacity=16)


def test_bench_channel_convention():
    ch = bench_channels()
    assert ch["t_s"] == "s"
    for k in (1, 2, 3):
        for leaf in ("stroke_cmd_mm", "frame_byte", "setpoint_word", "nominal_mm", "actual_mm",
                     "p1_bar", "p2_bar", "scon", "spos"):
            assert f"a{k}.{leaf}" in ch
    assert ch["a2.setpoint_word"] == "0.01 mm" and ch["a3.p1_bar"] == "bar"
    assert {"pose.roll_rad", "pose.pitch_rad", "pose.heave_m", "plc.frames_received",
            "plc.frames_refused"} <= set(ch)
    assert len(bench_channels(extra={"vest.roll_sensed_rad_s": "rad/s"})) == len(ch) + 1


def test_growth_and_columns_by_doubling():
    rec = _small()
    n = 1000  # > capacity 16: the buffer doubles several times
    for i in range(n):
        rec.append((i * 1e-3, 10.0 + i, 9.0 + i))
    assert len(rec) == n
    assert np.array_equal(rec["a1.actual_mm"], 9.0 + np.arange(n))
    assert np.array_equal(rec.t, np.arange(n) * 1e-3)
    with pytest.raises(ValueError):
        rec["t_s"][0] = 5.0  # views are read-only


def test_save_load_round_trip_exact(tmp_path):
    rng = np.random.default_rng(1)
    ch = bench_channels()
    rec = Recorder(ch, metadata={"kind": "lap", "seed": np.int64(7)})
    block = rng.normal(size=(2500, len(ch)))
    block[:, rec.index("t_s")] = np.arange(2500) * 1e-3
    block[5, rec.index("a1.p1_bar")] = np.nan
    rec.extend(block[:1000])
    for row in block[1000:]:
        rec.append(row)
    path = rec.save(tmp_path / "run")
    assert path.name == "run.npz" and path.exists()
    back = Recorder.load(path)
    assert back.channels == rec.channels and back.units == rec.units
    assert back.metadata == {"kind": "lap", "seed": 7}
    for name in ch:
        assert np.array_equal(back[name], rec[name], equal_nan=True), name
    back.append(np.full(len(ch), 9.0))  # a loaded recording keeps accepting later times
    assert len(back) == 2501


def test_saved_file_is_one_npz_with_json_metadata(tmp_path):
    rec = _small()
    rec.append([0.0, 1.0, 2.0])
    path = rec.save(tmp_path / "r.npz")
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["__meta__"][()]))
        assert meta["units"]["a1.actual_mm"] == "mm"
        assert meta["channels"] == ["t_s", "a1.nominal_mm", "a1.actual_mm"]
        assert z["a1.nominal_mm"].tolist() == [1.0]


def test_append_dict_strict_and_hold():
    rec = _small()
    rec.append_dict({"t_s": 0.0, "a1.nominal_mm": 1.0, "a1.actual_mm": 2.0})
    with pytest.raises(RecordingError, match="'a1.actual_mm'"):
        rec.append_dict({"t_s": 1.0, "a1.nominal_mm": 1.0})
    with pytest.raises(RecordingError, match="unknown channel 'a9.actual_mm'"):
        rec.append_dict({"t_s": 1.0, "a1.nominal_mm": 1.0, "a1.actual_mm": 2.0, "a9.actual_mm": 0})
    rec2 = _small()
    rec2.append_dict({"t_s": 0.0, "a1.nominal_mm": 5.0}, hold=True)
    rec2.append_dict({"t_s": 0.001, "a1.actual_mm": 6.0}, hold=True)
    assert np.isnan(rec2["a1.actual_mm"][0])
    assert rec2["a1.nominal_mm"].tolist() == [5.0, 5.0]
    assert rec2["a1.actual_mm"][1] == 6.0


def test_bad_rows_name_the_channel():
    rec = _small()
    with pytest.raises(RecordingError, match="missing channel 'a1.actual_mm'"):
        rec.append([0.0, 1.0])
    with pytest.raises(RecordingError, match="expected 3"):
        rec.append([0.0, 1.0, 2.0, 3.0])
    with pytest.raises(RecordingError, match="'t_s'.*not finite"):
        rec.append([np.nan, 1.0, 2.0])
    with pytest.raises(RecordingError, match="'a1.nominal_mm'"):
        rec.append([0.0, "x", 2.0])
    rec.append([0.0, 1.0, 2.0])
    with pytest.raises(RecordingError, match="does not increase"):
        rec.append([0.0, 1.0, 2.0])
    with pytest.raises(RecordingError, match="unknown channel 'nope'"):
        rec["nope"]
    assert len(rec) == 1  # rejected rows changed nothing


def test_bad_declarations():
    with pytest.raises(RecordingError, match="time channel"):
        Recorder({"a1.actual_mm": "mm"})
    with pytest.raises(RecordingError, match="bad channel name"):
        Recorder({"t_s": "s", "a b": "mm"})


def test_load_rejects_foreign_file(tmp_path):
    p = tmp_path / "x.npz"
    np.savez(p, a=np.zeros(3))
    with pytest.raises(RecordingError, match="x.npz"):
        Recorder.load(p)


def test_extend_columns_equals_rows_and_checks_its_input():
    rows = _small()
    cols = _small()
    t = np.arange(40) * 1e-3
    block = np.column_stack([t, 10.0 + t, 9.0 + t])
    rows.extend(block[:5])
    cols.extend(block[:5])          # a block after rows, then columns after it: one buffer, grown
    rows.extend(block[5:])
    cols.extend_columns({"t_s": t[5:], "a1.nominal_mm": 10.0 + t[5:], "a1.actual_mm": 9.0 + t[5:]})
    for name in rows:
        assert np.array_equal(rows[name], cols[name])
    part = _small()
    part.extend_columns({"t_s": t, "a1.actual_mm": 9.0 + t})    # a channel not given is NaN
    assert np.isnan(part["a1.nominal_mm"]).all() and np.array_equal(part["a1.actual_mm"], 9.0 + t)
    bad = _small()
    for columns, words in (({"t_s": t, "a9.x": t}, "unknown channel 'a9.x'"),
                           ({"a1.actual_mm": t}, "missing channel 't_s'"),
                           ({"t_s": t, "a1.actual_mm": t[:3]}, "does not match 40 rows"),
                           ({"t_s": t[::-1]}, "does not increase")):
        with pytest.raises(RecordingError, match=words):
            bad.extend_columns(columns)
        assert len(bad) == 0        # a refused block leaves nothing behind
