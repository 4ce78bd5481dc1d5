"""Acceptance tests of the bench as measurements with limits (OpenHTF style) and signal metrics."""
from hil.acceptance.measurement import (
    FAIL,
    INFO,
    PASS,
    SEED_LIMITS,
    Limit,
    Measurement,
    TestResult,
    Verdict,
    render_table,
    table_5_1_measurements,
)

__all__ = ["FAIL", "INFO", "PASS", "SEED_LIMITS", "Limit", "Measurement", "TestResult", "Verdict",
           "render_table", "table_5_1_measurements"]
