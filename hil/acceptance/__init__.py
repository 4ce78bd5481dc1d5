"""Acceptance tests of the bench as measurements with limits (OpenHTF style) and signal metrics."""
from hil.acceptance.measurement import FAIL, INFO, PASS, Measurement, TestResult, Verdict, render_table

__all__ = ["FAIL", "INFO", "PASS", "Measurement", "TestResult", "Verdict", "render_table"]
