"""Measurements: inclusive limits, NaN fails, INFO never fails, report.json schema."""
from __future__ import annotations

import json
import math

import pytest

from hil.acceptance import FAIL, INFO, PASS, Measurement, TestResult, Verdict

SRC = "seed Table 3-1 (position tolerance 1.0 mm)"


@pytest.mark.parametrize(
    ("value", "low", "high", "outcome"),
    [
        (-1.0, -1.0, 1.0, PASS), (1.0, -1.0, 1.0, PASS),  # limits are inclusive
        (1.0000001, -1.0, 1.0, FAIL), (-1.0000001, -1.0, 1.0, FAIL),
        (5.0, None, 1.0, FAIL), (-1e9, None, 1.0, PASS),
        (0.5, 1.0, None, FAIL), (1e9, 1.0, None, PASS),
        (math.nan, -1.0, 1.0, FAIL), (math.inf, None, None, FAIL), (0.0, None, None, PASS),
    ],
)
def test_outcome_at_limits(value, low, high, outcome):
    src = SRC if (low is not None or high is not None) else ""
    assert Measurement("m", value, "mm", low, high, src).outcome == outcome


def test_informational_never_fails():
    m = Measurement("response_time", math.nan, "s", informational=True)
    assert m.outcome == INFO and m.passed
    r = TestResult("step", [m, Measurement("e", 0.2, "mm", -1, 1, SRC)])
    assert r.outcome == PASS


def test_limits_need_a_source_and_order():
    with pytest.raises(ValueError, match="source"):
        Measurement("m", 1.0, "mm", -1.0, 1.0)
    with pytest.raises(ValueError, match="low"):
        Measurement("m", 1.0, "mm", 2.0, 1.0, SRC)
    with pytest.raises(ValueError, match="not a number"):
        Measurement("m", "abc", "mm")


def test_verdict_fails_if_any_fails_or_empty():
    r = Verdict("lap", metadata={"lap": "x.npz"})
    assert r.outcome == FAIL  # nothing measured is not a pass
    r.measure("a1.err_max", 0.78, "mm", None, 1.0, SRC)
    assert r.outcome == PASS and r.exit_code == 0
    r.measure("a2.err_max", 1.3, "mm", None, 1.0, SRC)
    assert r.outcome == FAIL and r.exit_code == 1
    assert [m.name for m in r.failures] == ["a2.err_max"]
    with pytest.raises(ValueError, match="duplicate"):
        r.measure("a2.err_max", 0.0)


def test_to_dict_schema_and_strict_json(tmp_path):
    r = TestResult("step-test", metadata={"axis": 1, "from_mm": 10.0, "nan_meta": math.nan})
    r.measure("a1.final_error_mm", -0.78, "mm", -1.0, 1.0, SRC)
    r.measure("a1.settle_s", math.nan, "s", None, 1.4, "seed Fig 3-9 (response 1.4 s)")
    r.measure("a1.p1_peak_bar", 2.9, "bar", informational=True)
    d = r.to_dict()
    assert d["outcome"] == FAIL and d["schema"] == "hil-report/1" and d["name"] == "step-test"
    assert d["metadata"]["axis"] == 1 and d["metadata"]["nan_meta"] is None
    assert d["counts"] == {PASS: 1, FAIL: 1, INFO: 1}
    for m in d["measurements"]:
        assert {"name", "value", "units", "low", "high", "outcome", "source"} <= set(m)
    assert d["measurements"][1]["value"] is None and d["measurements"][1]["outcome"] == FAIL
    text = r.to_json(tmp_path / "report.json", kind="step")
    back = json.loads((tmp_path / "report.json").read_text())
    assert back == json.loads(text) and back["kind"] == "step"
    again = TestResult.from_dict(back)
    assert again.outcome == FAIL and math.isnan(again["a1.settle_s"].value)
    assert again["a1.final_error_mm"].source == SRC


def test_render_table_lists_every_measurement():
    r = TestResult("lap")
    r.measure("a1.tracking_rms_mm", 0.31, "mm", None, 1.0, SRC)
    r.measure("a2.vel_peak_m_s", 0.25, "m/s", None, 0.2, "seed Table 5-1")
    out = r.render_table()
    lines = out.splitlines()
    assert lines[-1].startswith("VERDICT: FAIL")
    assert any(line.startswith("PASS") and "a1.tracking_rms_mm" in line for line in lines)
    assert any(line.startswith("FAIL") and "seed Table 5-1" in line for line in lines)


def test_seed_limits_and_table_5_1_helper():
    from hil.acceptance import SEED_LIMITS, table_5_1_measurements
    from hil.acceptance.signals import MotionPeaks

    # seed 5.2.4 simulated lap maxima for actuator 3 all lie inside Table 5-1
    ok = table_5_1_measurements("a3", MotionPeaks(0.0848, 0.1570, 1.5230))
    assert [m.outcome for m in ok] == [PASS, PASS, PASS]
    assert ok[1].name == "a3.velocity_peak_m_s" and "Table 5-1" in ok[1].source
    edge = table_5_1_measurements("a1", MotionPeaks(0.1, 0.2, 2.0000001))
    assert [m.outcome for m in edge] == [PASS, PASS, FAIL]
    # seed Fig 3-9: final error -0.78 mm is within the Table 3-1 tolerance
    assert SEED_LIMITS["final_error_mm"].measure("a1.final_error_mm", 69.21 - 69.99).outcome == PASS
    assert SEED_LIMITS["stroke_mm"].measure("s", 9.99).outcome == FAIL


# -- limits compared within LIMIT_RTOL / LIMIT_ATOL -----------------------------------------------
# 2.000000000000415 is 2.0 plus float round-off (about 930 ulp of 2.0, far below LIMIT_RTOL * 2 =
# 2e-9); 2.0000001 is 1e-7 over, 50 times the tolerance: a real excess.
@pytest.mark.parametrize(
    ("value", "low", "high", "outcome"),
    [
        (2.000000000000415, None, 2.0, PASS), (2.0000001, None, 2.0, FAIL),
        (2.0 + 1.9e-9, None, 2.0, PASS), (2.0 + 2.1e-9, None, 2.0, FAIL),  # tol = 1e-9 * 2.0
        (-2.000000000000415, -2.0, None, PASS), (-2.0000001, -2.0, None, FAIL),
        # negative limits: the tolerance is relative to abs(limit), on the outside of the band
        (-1.0 + 5e-10, None, -1.0, PASS), (-0.9999999, None, -1.0, FAIL),
        (-3.0 - 2.9e-9, -3.0, -1.0, PASS), (-3.0 - 3.1e-9, -3.0, -1.0, FAIL),
        # a zero limit has no relative scale: LIMIT_ATOL = 1e-12 decides
        (5e-13, None, 0.0, PASS), (2e-12, None, 0.0, FAIL), (-5e-13, 0.0, None, PASS), (-2e-12, 0.0, None, FAIL),
        # a small limit uses the larger of the two: 1e-9 * 1e-6 = 1e-15 < LIMIT_ATOL
        (1e-6 + 9e-13, None, 1e-6, PASS), (1e-6 + 1.1e-12, None, 1e-6, FAIL),
    ],
)
def test_limits_within_numerical_tolerance(value, low, high, outcome):
    assert Measurement("m", value, "m/s^2", low, high, SRC).outcome == outcome


def test_limit_tolerance_constants():
    from hil.acceptance.measurement import LIMIT_ATOL, LIMIT_RTOL, limit_tolerance

    assert (LIMIT_RTOL, LIMIT_ATOL) == (1e-9, 1e-12)
    assert limit_tolerance(2.0) == 2e-9 and limit_tolerance(-130.0) == pytest.approx(1.3e-7, rel=1e-12)
    assert limit_tolerance(0.0) == 1e-12
    # the Table 5-1 acceleration limit: 2.000000000000415 m/s^2 (a computed peak) passes
    from hil.acceptance import SEED_LIMITS

    assert SEED_LIMITS["acceleration_peak_m_s2"].measure("a", 2.000000000000415).outcome == PASS


# --- found by the full make mutate run ----------------------------------------------------------
def test_a_point_limit_low_equal_to_high_is_allowed():
    """frames.accounting_error is judged 0..0: low == high is a limit, low > high is refused."""
    assert Measurement("x", 0.0, "1", 0.0, 0.0, SRC).outcome == PASS
    assert Measurement("x", 1.0, "1", 0.0, 0.0, SRC).outcome == FAIL
    with pytest.raises(ValueError, match="low 1.0 > high 0.0"):
        Measurement("x", 0.0, "1", 1.0, 0.0, SRC)


def test_the_seeds_limits_by_their_numbers():
    """Typed in from the seed, not taken from the module (a mutant changes both alike)."""
    from hil.acceptance import SEED_LIMITS
    assert (SEED_LIMITS["step_response_s"].low, SEED_LIMITS["step_response_s"].high) == (None, 1.4)
    assert (SEED_LIMITS["stroke_mm"].low, SEED_LIMITS["stroke_mm"].high) == (10.0, 130.0)
    assert (SEED_LIMITS["final_error_mm"].low, SEED_LIMITS["final_error_mm"].high) == (-1.0, 1.0)
    assert SEED_LIMITS["tracking_error_abs_mm"].high == 1.0


def test_a_report_of_another_schema_is_refused_newer_or_older():
    doc = TestResult("x").to_dict()
    for schema in ("hil-report/2", "hil-report/0", None):
        with pytest.raises(ValueError, match="report schema"):
            TestResult.from_dict({**doc, "schema": schema})
    assert TestResult.from_dict(doc).name == "x"


def test_the_table_keeps_its_columns_aligned_and_cuts_at_100_by_default():
    r = TestResult("lap")
    r.measure("a", 1.5, "mm", None, 2.0, "seed Table 3-1")
    r.measure("a_much_longer_name", 123456.0, "m/s^2", -1234.5, 1e6, "seed Table 5-1")   # columns 5, 7, 5 wide
    r.measure("b", 0.001, "s", informational=True)
    r.measure("long_source", 1.0, "1", None, 2.0, "x" * 200)
    from hil.acceptance.measurement import render_table
    lines = render_table(r).splitlines()                       # the commands' call: the default width
    assert lines == r.render_table().splitlines()
    head = lines[1]
    cols = [head.index(w) for w in ("MEASUREMENT", "UNITS", "SOURCE")]
    value_end, low_end, high_end = (head.index(w) + len(w) for w in ("VALUE", "LOW", "HIGH"))
    for line in lines[2:-1]:
        # left-justified columns start where their headings do, right-justified ones end there
        assert all(line[c - 2:c] == "  " and line[c] != " " for c in cols[:2]), line
        assert line[value_end - 1] != " " and line[value_end:value_end + 2] == "  ", line
        assert line[low_end - 1] != " " and line[high_end - 1] != " ", line
        if len(line) > cols[2]:                                 # a row with a source: it starts there too
            assert line[cols[2] - 2:cols[2]] == "  " and line[cols[2]] != " ", line
    # each column as wide as its widest cell: the widest ones stand two spaces apart
    assert "a_much_longer_name  1.2346e+05  m/s^2  -1234.5  1e+06  seed Table 5-1" in "\n".join(lines)
    cut = [line for line in lines if "long_source" in line][0]
    assert len(cut) == 100 and cut.endswith("…")                 # cut to 100 columns, marked
    assert all(len(line) <= 100 for line in lines)
    whole = [line for line in lines if line.startswith("PASS") and " a " in line][0]
    assert not whole.endswith("…")                                # a line that fits is kept whole


def test_a_line_exactly_the_width_is_not_cut():
    r = TestResult("lap")
    r.measure("m", 1.0, "1", None, 2.0, "s")
    natural = r.render_table(width=1000).splitlines()[2]
    assert r.render_table(width=len(natural)).splitlines()[2] == natural
    assert r.render_table(width=len(natural) - 1).splitlines()[2] == natural[:len(natural) - 2] + "…"
