"""Bench mode between two real processes on loopback: `hil rig` plays the PLC, `hil bench` streams a lap."""
from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

pytestmark = pytest.mark.hil

HIL = [sys.executable, "-m", "hil.cli"]


@pytest.fixture
def rig_process(repo):
    proc = subprocess.Popen(HIL + ["rig", "--udp-port", "0", "--easyip-port", "0", "--quiet"], cwd=repo,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    m = re.search(r"frames udp://127\.0\.0\.1:(\d+) \| EasyIP udp://127\.0\.0\.1:(\d+)", line)
    if not m:
        proc.kill()
        pytest.fail(f"hil rig did not start: {line!r} {proc.stderr.read()}")
    yield int(m.group(1)), int(m.group(2))
    proc.terminate()
    proc.communicate(timeout=10)
    assert proc.returncode == 0


def test_bench_streams_lap_to_rig_process_and_reads_back(rig_process, repo, report_dir):
    udp, easyip = rig_process
    out = report_dir("bench-loopback")
    r = subprocess.run(HIL + ["bench", "--plc", f"127.0.0.1:{udp}", "--easyip-port", str(easyip), "synthetic",
                              "--duration", "12", "--report", str(out)], cwd=repo, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "virtual rig run first: PASS" in r.stdout
    rep = json.loads((out / "report.json").read_text())
    m = {x["name"]: x for x in rep["measurements"]}
    assert m["easyip.read_fraction"]["value"] >= 0.9
    # the real-time rig follows the stream (actual read back against the PLC's setpoint word,
    # which it lags by its profile) and is parked back at the 70 mm zero point
    # (Table 3-1 tolerance 1 mm, plus the 0.8 mm the CMAX stops short)
    assert 0.0 <= m["a1.lag_s"]["value"] <= 0.5
    assert m["a1.setpoint_correlation"]["value"] > 0.9
    assert abs(m["a1.parked_mm"]["value"] - 70.0) <= 2.0
    assert (out / "virtual" / "report.json").exists() and (out / "index.html").exists()


def test_bench_refuses_non_loopback_without_allow_motion(repo, tmp_path):
    # 192.0.2.1 is TEST-NET-1: refused before anything is run or sent
    r = subprocess.run(HIL + ["bench", "--plc", "192.0.2.1", "synthetic", "--report", str(tmp_path)], cwd=repo,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "--allow-motion" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "virtual").exists()


def test_bench_refuses_to_stream_when_the_virtual_run_fails(repo, tmp_path):
    # 3-DOF with independent loops fails on the virtual rig (rear pair): nothing is streamed
    r = subprocess.run(HIL + ["bench", "--plc", "127.0.0.1:9", "--platform", "3dof", "synthetic", "--duration", "40",
                              "--report", str(tmp_path)], cwd=repo, capture_output=True, text=True, timeout=300)
    assert r.returncode == 1 and "refusing to stream" in r.stderr, r.stdout[-2000:] + r.stderr[-2000:]
    assert (tmp_path / "virtual" / "report.json").exists() and not (tmp_path / "report.json").exists()
