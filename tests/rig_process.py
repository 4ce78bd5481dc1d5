"""`hil rig` as a real process for the tests that need one (bench mode, the fail-safe program over EasyIP)."""
from __future__ import annotations

import re
import subprocess
import sys

import pytest

HIL = [sys.executable, "-m", "hil.cli"]


def start_rig(repo, udp_port=0, easyip_port=0, *extra):
    """`hil rig` as a process; returns it and its (frame, EasyIP) ports once it listens."""
    proc = subprocess.Popen(HIL + ["rig", "--udp-port", str(udp_port), "--easyip-port", str(easyip_port), "--quiet",
                                   *extra], cwd=repo, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    m = re.search(r"frames udp://127\.0\.0\.1:(\d+) \| EasyIP udp://127\.0\.0\.1:(\d+)", line)
    if not m:
        proc.kill()
        pytest.fail(f"hil rig did not start: {line!r} {proc.stderr.read()}")
    return proc, int(m.group(1)), int(m.group(2))
