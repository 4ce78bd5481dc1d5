"""The vendored charting library is the release its README names, byte for byte, and ships in the wheel."""
from __future__ import annotations

import hashlib
import re
import tomllib
from pathlib import Path

import hil.report
from hil.report.chart_page import vendored

VENDOR = Path(hil.report.__file__).parent / "vendor"
ROOT = Path(__file__).resolve().parents[3]


def test_the_vendored_files_match_the_hashes_in_their_readme():
    readme = (VENDOR / "README.md").read_text()
    rows = dict(re.findall(r"^\| (uPlot\.[\w.]+) \| ([0-9a-f]{64}) \|$", readme, re.M))
    assert set(rows) == {"uPlot.iife.min.js", "uPlot.min.css"}
    for name, digest in rows.items():
        assert hashlib.sha256((VENDOR / name).read_bytes()).hexdigest() == digest, name
    version = re.search(r"uPlot (\d+\.\d+\.\d+)", readme).group(1)
    assert f"(v{version})" in vendored("uPlot.iife.min.js")[:120]
    assert "MIT License" in (VENDOR / "uPlot.LICENSE").read_text()


def test_the_wheel_carries_them():
    tool = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "hil.report.vendor" in tool["packages"]
    shipped = {p.name for pattern in tool["package-data"]["hil.report.vendor"] for p in VENDOR.glob(pattern)}
    assert {"uPlot.iife.min.js", "uPlot.min.css", "uPlot.LICENSE", "README.md"} <= shipped
