"""The report's interactive charts: decimation that keeps every peak, what each chart shows, failure links."""
from __future__ import annotations

import json

import numpy as np
import pytest

from hil.acceptance import Measurement, TestResult
from hil.bench.recorder import Recorder
from hil.report.chart_page import render_charts
from hil.report.charts import SOFT_END_MM, chart_data, decimate_aligned
from hil.report.html import script_json

FAULT = 1 << 3


def test_decimate_aligned_keeps_every_peak_on_one_time_axis():
    t = np.arange(200_000) * 1e-3
    a, b = np.sin(t), np.cos(3 * t)
    a[123_457], b[77] = 5.0, -7.0
    b[150_000:150_100] = np.nan
    td, (ad, bd) = decimate_aligned(t, [a, b], 4000)
    assert td.size == ad.size == bd.size <= 4000
    assert np.all(np.diff(td) >= 0)
    assert np.nanmax(ad) == 5.0 and np.nanmin(bd) == -7.0 and np.nanmin(ad) == a.min()
    # the peak's time moves by less than a bin
    bin_s = 200.0 / 2000
    assert abs(td[np.nanargmax(ad)] - t[123_457]) < bin_s
    # short signals are kept as they are; a bin of NaN only is NaN
    td2, (y2,) = decimate_aligned(t[:100], [a[:100]], 4000)
    assert np.array_equal(td2, t[:100]) and np.array_equal(y2, a[:100])
    y = np.full(10_000, np.nan)
    y[:10] = 1.0
    _, (yd,) = decimate_aligned(np.arange(10_000.0), [y], 100)
    assert yd[0] == 1.0 and np.isnan(yd[-1])


def _recording(t_end=20.0, dt=2e-3) -> Recorder:
    t = np.arange(0.0, t_end, dt)
    ch = {"t_s": "s"}
    for k in (1, 2, 3):
        ch |= {f"a{k}.actual_mm": "mm", f"a{k}.stroke_cmd_mm": "mm", f"a{k}.nominal_mm": "mm", f"a{k}.scon": "1",
               f"a{k}.spool": "1"}
    rec = Recorder(ch)
    cols = [t]
    for k in (1, 2, 3):
        cmd = 70 + 20 * np.sin(0.7 * t + k)
        act = 70 + 20 * np.sin(0.7 * (t - 0.2) + k)
        if k == 3:
            act = act + np.where(t > 12.0, 45.0 * np.exp(-((t - 15.0) / 0.5) ** 2), 0.0)   # past 130 mm at 15 s
        scon = np.where((t > 5.0) & (t < 6.0) & (k == 2), FAULT, 0)
        cols += [act, cmd, 70 + 20 * np.sin(0.7 * (t - 0.05) + k), scon, np.sin(5 * t)]
    rec.extend(np.column_stack(cols))
    return rec


def _result(**meta) -> TestResult:
    r = TestResult("lap", metadata={"driven_axes": [1, 2, 3], "lap_start_s": 2.0, "motion": {"from_s": 2.0}, **meta})
    r.add(Measurement("a3.actual_max_mm", 134.0, "mm", None, 130.0, "seed 6.2"))
    r.add(Measurement("a1.cmd_lag_s", 0.2, "s", None, 0.15, "README"))
    r.add(Measurement("a2.cmd_lag_s", 0.2, "s", informational=True))
    r.add(Measurement("a2.fault_events", 1, "1", None, 0, "CMAX"))
    return r


def test_the_charts_show_the_judged_signals_with_their_limits():
    rec = _recording()
    d = chart_data(rec, _result())
    ids = [c["id"] for c in d["charts"]]
    assert ids[:4] == ["a1-stroke", "a1-error", "a1-motion", "a1-valve"]
    assert {"antiphase", "roll", "pitch"} <= set(ids)
    by = {c["id"]: c for c in d["charts"]}
    stroke = by["a2-stroke"]
    assert [ln["y"] for ln in stroke["lines"]] == list(SOFT_END_MM)
    assert [s["label"] for s in stroke["series"]] == ["commanded (frame)", "CMAX nominal", "actual"]
    assert any(s[2] == "fault" and s[0] <= 5.1 and s[1] >= 5.9 for s in stroke["spans"])
    assert not any(s[2] == "fault" for s in by["a1-stroke"]["spans"])
    # the judged error: actual - commanded delayed by the measured lag (0.2 s here): about 0 after the lap start
    err = by["a1-error"]
    judged = np.array(err["series"][0]["values"], dtype=float)
    raw = np.array(err["series"][1]["values"], dtype=float)
    assert "0.200 s lag removed (judged)" in err["series"][0]["label"]
    tt = np.array(err["t"])
    assert np.all(np.isnan(judged[tt < 2.0])) and np.nanmax(np.abs(judged)) < 0.05 and np.nanmax(np.abs(raw)) > 2
    # Table 5-1 fractions, the legend scaled back to units
    mot = by["a1-motion"]
    assert [s["unit"] for s in mot["series"]] == ["m", "m/s", "m/s^2"] and mot["t"][0] >= 2.0
    assert np.nanmax(np.abs(np.array(mot["series"][0]["values"], dtype=float))) == pytest.approx(0.2, abs=0.01)
    json.loads(script_json(d))        # strict JSON: no NaN


def test_each_failure_links_to_the_chart_that_shows_it_zoomed_to_where():
    d = chart_data(_recording(), _result())
    links = d["links"]
    assert set(links) == {"a3.actual_max_mm", "a1.cmd_lag_s", "a2.fault_events"}     # failures only
    mx = links["a3.actual_max_mm"]
    assert mx["chart"] == "a3-stroke" and mx["t0"] < 15.0 < mx["t1"] and mx["t1"] - mx["t0"] <= 8.0
    assert links["a1.cmd_lag_s"]["chart"] == "a1-error"
    f = links["a2.fault_events"]
    assert f["chart"] == "a2-stroke" and f["t0"] <= 5.0 and f["t1"] >= 6.0


def test_a_held_axis_is_one_stroke_chart_and_no_platform_charts():
    d = chart_data(_recording(), _result(driven_axes=[1]))
    ids = [c["id"] for c in d["charts"]]
    assert "a2-stroke" in ids and "a2-error" not in ids and "a2-motion" not in ids
    assert "roll" not in ids and "antiphase" not in ids
    assert [s["label"] for s in d["charts"][ids.index("a2-stroke")]["series"]] == ["actual"]


def test_no_samples_no_charts():
    assert chart_data(None) is None
    assert chart_data(Recorder({"t_s": "s", "x": "1"})) is None
    assert render_charts({"charts": []}) == ""


def test_the_fragment_is_offline_and_names_every_chart():
    d = chart_data(_recording(), _result())
    page = render_charts(d)
    for c in d["charts"]:
        assert f'id="chart-{c["id"]}"' in page and f'data-chart="{c["id"]}"' in page
    assert "<script src" not in page and "uPlot" in page and 'id="hil-zoom-all"' in page


def test_a_fail_safe_programs_safe_state_is_shaded_and_its_failures_linked():
    rec = _recording()
    t = rec["t_s"]
    cols = {c: rec[c] for c in rec.channels}
    cols["plc.safe_status"] = np.where((t > 8.0) & (t < 11.0), 5.0, 0.0)
    r = _result()
    r.add(Measurement("safe.reached_after_fault_s", 0.9, "s", None, 0.5, "README"))
    d = chart_data(cols, r)
    stroke = next(c for c in d["charts"] if c["id"] == "a1-stroke")
    safe = [s for s in stroke["spans"] if s[2] == "safe"]
    assert len(safe) == 1 and safe[0][0] == pytest.approx(8.0, abs=0.01) and safe[0][1] == pytest.approx(11.0, abs=0.01)
    link = d["links"]["safe.reached_after_fault_s"]
    assert link["chart"] == "a1-stroke" and link["t0"] <= 8.0 and link["t1"] >= 11.0


def test_the_judged_error_is_drawn_only_where_the_verdict_takes_it():
    rec = _recording()
    cols = {c: rec[c] for c in rec.channels}
    t = cols["t_s"]
    cols["a1.actual_mm"] = cols["a1.actual_mm"] + np.where((t > 0.5) & (t < 1.0), 80.0, 0.0)   # before the lap
    frozen = [{"axis": 1, "t_start_s": 9.0, "t_end_s": 11.0}]
    d = chart_data(cols, _result(frozen=frozen))
    err = next(c for c in d["charts"] if c["id"] == "a1-error")
    tt, judged = np.array(err["t"]), np.array(err["series"][0]["values"], dtype=float)
    assert np.all(np.isnan(judged[(tt > 9.05) & (tt < 10.95)])) and np.isfinite(judged[(tt > 12) & (tt < 13)]).all()
    unjudged = [s[:2] for s in err["spans"] if s[2] == "unjudged"]
    assert any(a <= 9.01 and b >= 10.99 for a, b in unjudged) and any(a <= 0.01 and b >= 1.99 for a, b in unjudged)
    # the stroke peak before the lap (not judged) does not pull the link there
    r = _result(frozen=frozen)
    r.add(Measurement("a1.actual_max_mm", 131.0, "mm", None, 130.0, "seed 6.2"))
    link = chart_data(cols, r)["links"]["a1.actual_max_mm"]
    lap = t >= 2.0
    peak = t[lap][np.argmax(cols["a1.actual_mm"][lap])]         # the in-lap peak, not the 150 mm before it
    assert link["t0"] == pytest.approx(max(peak - 4.0, 0.0), abs=0.01)
    assert link["t1"] == pytest.approx(min(peak + 4.0, t[-1]), abs=0.01)


def test_the_spool_spectrum_chart_is_on_a_frequency_axis_with_the_10hz_split():
    d = chart_data(_recording(), _result())
    spec = next(c for c in d["charts"] if c["id"] == "spool-spectrum")
    assert spec["x"] == "frequency" and [s["label"] for s in spec["series"]] == ["actuator 1", "actuator 2",
                                                                                "actuator 3"]
    f = np.array(spec["t"])
    assert f[0] == 0.0 and f[-1] <= 100.0 and spec["spans"][0][0] == 10.0
    # the spool is sin(5 t): 0.8 Hz, the spectrum's peak there
    psd = np.array(spec["series"][0]["values"], dtype=float)
    assert abs(f[np.nanargmax(psd)] - 5 / (2 * np.pi)) <= f[1]          # within one bin
