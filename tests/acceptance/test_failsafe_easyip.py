"""The fail-safe program between real processes on loopback: `hil rig` runs three_axis_failsafe.awl
in real time, the test sends frames over UDP and stops (a sender stall), and `hil safe-status`
reads the status word over EasyIP and acknowledges the trip (issue 9 item 4: "reports it in a
status word the bench reads over EasyIP, and needs an explicit acknowledgement to resume")."""
from __future__ import annotations

import socket
import subprocess
import sys
import time

import pytest

import hil_fixtures
from hil.bench import safe_state as S
from hil.cueing.frame import load_layout
from plc_emulator.net.easyip import TYPE_FLAG, TYPE_OUTPUT
from plc_emulator.net.easyip_server import EasyIpClient

from rig_process import start_rig

pytestmark = pytest.mark.hil

HIL = [sys.executable, "-m", "hil.cli"]
ARMED_BIT = 1          # FW202.1: every axis acknowledged START (the program's header)


def _send(udp_port: int, strokes, seconds: float) -> None:
    frame = load_layout().encode_strokes(strokes)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        for _ in range(int(seconds * 100)):
            s.sendto(frame, ("127.0.0.1", udp_port))
            time.sleep(0.01)


def _until(what, check, timeout_s: float):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        value = check()
        if value:
            return value
        time.sleep(0.05)
    pytest.fail(f"{what} not within {timeout_s:g} s")


def _safe_status(easyip: int, *extra) -> subprocess.CompletedProcess:
    return subprocess.run(HIL + ["safe-status", "--easyip-port", str(easyip), *extra], capture_output=True,
                          text=True, timeout=60)


@pytest.fixture
def failsafe_rig(repo):
    proc, udp, easyip = start_rig(repo, 0, 0, "--platform", "3dof", "--control", "platform",
                                  "--program", str(hil_fixtures.THREE_AXIS_FAILSAFE))
    client = EasyIpClient("127.0.0.1", easyip, timeout_s=2.0)
    yield udp, easyip, client
    client.close()
    proc.terminate()
    proc.communicate(timeout=10)


def test_stall_is_reported_over_easyip_and_resumes_only_after_hil_safe_status_ack(failsafe_rig):
    udp, easyip, plc = failsafe_rig
    flags = lambda: plc.read(TYPE_FLAG, S.STATUS_WORD, 3)           # noqa: E731  FW200, FW201, FW202
    _until("start-up (every axis ACK)", lambda: flags()[2] >> ARMED_BIT & 1, 60.0)
    r = _safe_status(easyip)
    assert r.returncode == 0 and "normal operation" in r.stdout, r.stdout + r.stderr
    r = _safe_status(easyip, "--plc", f"127.0.0.1:{udp}")             # the --plc that hil bench and hil send take
    assert r.returncode == 0 and "normal operation" in r.stdout, r.stdout + r.stderr
    assert _safe_status(easyip, "--ack").returncode == 1             # nothing to acknowledge

    _send(udp, (20, 20, 20), 1.0)                                     # then the sender stalls
    _until("the safe state reached", lambda: S.bit(flags()[0], S.REACHED), 10.0)
    r = _safe_status(easyip)
    assert r.returncode == 0, r.stderr
    assert "frame stall" in r.stdout and "safe state reached" in r.stdout, r.stdout
    out = plc.read(TYPE_OUTPUT, 128, 12)
    assert [out[2], out[6], out[10]] == [7000] * 3                    # level at the 70 mm zero point

    _send(udp, (30, 30, 30), 0.5)                                     # frames again: still held
    assert S.bit(flags()[0], S.ACTIVE)
    assert plc.read(TYPE_OUTPUT, 130, 1) == [7000]

    r = _safe_status(easyip, "--ack")
    assert r.returncode == 0 and "acknowledgement taken" in r.stdout, r.stdout + r.stderr
    assert flags()[0] == 1 << S.RESUMING                             # taken; the ramp waits for frames
    assert plc.read(TYPE_OUTPUT, 130, 1) == [7000]
    _send(udp, (30, 30, 30), 0.3)                                     # 40 mm away: ramping, 0.4 mm a tick
    assert 3000 < plc.read(TYPE_OUTPUT, 130, 1)[0] < 7000
    _send(udp, (30, 30, 30), 2.0)
    _until("setpoints from frames again", lambda: plc.read(TYPE_OUTPUT, 130, 1) == [3000], 5.0)
    _until("FW200 back to 0", lambda: flags()[0] == 0, 5.0)


def test_ack_of_a_non_loopback_plc_needs_allow_motion(repo):
    # refused before any socket is opened: nothing is sent anywhere
    r = _safe_status(995, "--plc", "192.0.2.1", "--ack")
    assert r.returncode == 2 and "--allow-motion" in r.stderr, r.stderr
