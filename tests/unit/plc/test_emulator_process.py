"""End to end over real loopback sockets: the emulator as its own process, a client playing the CMAX."""
from __future__ import annotations

import re
import socket
import subprocess
import sys
import time

import pytest

from plc_emulator.net.easyip import TYPE_INPUT, TYPE_OUTPUT
from plc_emulator.net.easyip_server import EasyIpClient
from plc_helpers import APPENDIX_C, REPO, frame

# SCON ENABLED|OPEN|24VL|OPM1 and SPOS ACK|MC|REF: what a CMAX in direct mode, homed, reports
CMAX_READY = (0x01 | 0x02 | 0x10 | 0x40) | (0x02 | 0x04 | 0x80) << 8


@pytest.fixture
def emulator():
    proc = subprocess.Popen([sys.executable, "-m", "plc_emulator", str(APPENDIX_C), "--udp-port", "0",
                             "--easyip-port", "0", "--scan-ms", "2"], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    m = re.search(r"frames udp://127\.0\.0\.1:(\d+) \| EasyIP udp://127\.0\.0\.1:(\d+)", line)
    assert m, f"unexpected banner {line!r}; stderr: {proc.stderr.read() if proc.poll() is not None else ''}"
    yield int(m.group(1)), int(m.group(2)), proc
    proc.terminate()
    out, _ = proc.communicate(timeout=10)
    assert proc.returncode == 0, "the emulator stops cleanly on SIGTERM"


def wait_for(pred, timeout_s=5.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.01)
    return False


def test_frames_in_ow130_out_over_easyip(emulator):
    udp_port, easyip_port, _ = emulator
    client = EasyIpClient("127.0.0.1", easyip_port)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        assert wait_for(lambda: client.read(TYPE_OUTPUT, 128, 1)[0] & 1), "P1 sets ENABLE"
        client.write(TYPE_INPUT, 128, [CMAX_READY])
        assert wait_for(lambda: client.read(TYPE_OUTPUT, 128, 1)[0] >> 9 & 1), "P1 reaches START"
        assert client.read(TYPE_OUTPUT, 130, 1) == [1100]
        for stroke, expected in [(70, 7000), (131, 7000), (10, 1000), (9, 1000), (130, 13000)]:
            tx.sendto(frame(stroke), ("127.0.0.1", udp_port))
            assert wait_for(lambda e=expected: client.read(TYPE_OUTPUT, 130, 1) == [e], 2.0), stroke
        assert client.read(TYPE_INPUT, 128, 1) == [CMAX_READY], "bare slot keeps what EasyIP wrote"
    finally:
        client.close()
        tx.close()


def test_bad_program_exits_2_naming_line(tmp_path):
    bad = tmp_path / "bad.awl"
    bad.write_text("STEP 0\n  THEN SET Q1.0\n")
    r = subprocess.run([sys.executable, "-m", "plc_emulator", str(bad), "--udp-port", "0", "--easyip-port", "0"],
                       capture_output=True, text=True, timeout=30, cwd=REPO)
    assert r.returncode == 2 and f"{bad}:2:12" in r.stderr and "Traceback" not in r.stderr
