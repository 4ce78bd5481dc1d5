"""`hil send` parks the rig on SIGTERM and SIGHUP as on SIGINT, and a storm of back-to-back SIGINTs
from a second process cannot abort the park (issue 26 item 4). Real processes on loopback: the
sender, a second process that signals it, and this test as the receiving PLC."""
from __future__ import annotations

import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from hil.cueing.frame import load_layout

pytestmark = pytest.mark.hil

LAYOUT = load_layout()
STORM = "import os, signal, sys\nfor _ in range(int(sys.argv[2])): os.kill(int(sys.argv[1]), signal.SIGINT)\n"


def _strokes(datagrams) -> np.ndarray:
    return np.array([[LAYOUT.decode(d)[f"stroke{i}_mm"] for i in (1, 2, 3)] for d in datagrams], float)


def _stop_mid_lap(repo, stop) -> tuple[subprocess.CompletedProcess, np.ndarray]:
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(0.05)
    port = rx.getsockname()[1]
    proc = subprocess.Popen([sys.executable, "-m", "hil.cli", "send", "synthetic", "--plc", f"127.0.0.1:{port}",
                             "--cueing", "3dof"], cwd=repo, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    got, signalled = [], False
    end = time.monotonic() + 120
    try:
        while time.monotonic() < end:
            try:
                got.append(rx.recv(2048))
            except TimeoutError:
                if proc.poll() is not None:
                    break
                continue
            strokes = _strokes(got[-1:])[0]
            if not signalled and len(got) > 400 and np.abs(strokes - 70).max() >= 3:   # mid-lap, off the zero point
                stop(proc.pid)
                signalled = True
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
        rx.close()
    assert signalled, "the lap never left the zero point"
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err), _strokes(got)


def _parked(res, strokes) -> None:
    assert res.returncode == 1, res.stderr                 # interrupted
    assert "rig parked at 70 mm" in res.stdout, res.stdout + res.stderr
    assert tuple(strokes[-1]) == (70.0, 70.0, 70.0)         # the last frame is the zero point
    assert np.abs(np.diff(strokes[-150:], axis=0)).max() <= 2     # reached by a ramp, not a jump


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_a_service_stop_or_a_closed_terminal_parks_the_rig(repo, sig):
    res, strokes = _stop_mid_lap(repo, lambda pid: __import__("os").kill(pid, sig))
    _parked(res, strokes)
    assert sig.name in res.stdout


def test_storms_of_200_sigints_from_another_process_always_leave_the_rig_parked(repo):
    for _ in range(3):      # three storms; each run takes about 7 s of suite time
        res, strokes = _stop_mid_lap(
            repo, lambda pid: subprocess.run([sys.executable, "-c", STORM, str(pid), "200"], check=False))
        _parked(res, strokes)
