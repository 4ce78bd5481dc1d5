"""PLC benchmarks (print ratios; no timed assertions): interpreter vs hand-written ceiling, UDP ingest."""
from __future__ import annotations

import subprocess
import sys
import time

from plc_emulator.net.receive import UdpReceiver
from plc_emulator.station import Station
from plc_helpers import APPENDIX_C, Rig, frame

N_SCANS = 100_000


def _handwritten_appendix_c(mem, udp):
    """Appendix C as a hand-written Python function on the same operand image (the ceiling)."""
    I, O, F, R, FU = (mem.areas[a] for a in ("I", "O", "F", "R", "FU"))
    state = {"p0": 0, "p3": -1, "p4": -1}

    def scan():
        s = state
        # P0: SET P1 once (P1 is parked in STEP 6 here), then loop SET P3 / SET P4 / JMP
        if s["p0"] == 1:
            if s["p3"] < 0:
                s["p3"] = 0
            s["p0"] = 2
        elif s["p0"] == 2:
            if s["p4"] < 0:
                s["p4"] = 0
            s["p0"] = 3
        else:
            s["p0"] = 1
        # P1 STEP 6: JMP TO 6 (nothing)
        if s["p3"] == 0:
            udp.call((1024, 4))
            R[103] = FU[32]
            x = F[15]
            R[103] = (x & 255) << 8 | x >> 8
            x = F[18]
            R[104] = (x & 255) << 8 | x >> 8
            x = F[21]
            R[105] = (x & 255) << 8 | x >> 8
            s["p3"] = 1
        elif s["p3"] == 1:
            R[106] = R[103] & 255
            R[107] = R[104] & 255
            R[108] = R[105] & 255
            s["p3"] = -1
        if s["p4"] == 0:
            if I[128] >> 9 & 1:
                s["p4"] = 1
        elif s["p4"] == 1:
            if 10 <= R[106] <= 130:
                O[130] = R[106] * 100 & 65535
            s["p4"] = -1
    return scan


def _time(scan_fn, push) -> float:
    t0 = time.perf_counter()
    for k in range(N_SCANS):
        if k % 5 == 0:
            push(frame(10 + k % 120))
        scan_fn(k * 0.002)
    return N_SCANS / (time.perf_counter() - t0)


def test_bench_interpreter_vs_handwritten():
    rig = Rig()
    rig.start_up()
    cpu, st = rig.station.cpu, rig.station
    interp = _time(cpu.scan, st.receiver.push)
    hand_fn = _handwritten_appendix_c(st.memory, st.udp)
    hand = _time(lambda t: hand_fn(), st.receiver.push)
    full = _time(st.scan, st.receiver.push)
    print(f"\nAppendix C scans/s: interpreter {interp:,.0f} | hand-written {hand:,.0f} | "
          f"ratio hand/interp {hand / interp:.2f} (target <= 3) | with loopback CMAX bus {full:,.0f} "
          f"(target >= 20,000)")
    assert st.memory.word("OW130") % 100 == 0  # the programs really ran


SENDER = r"""
import socket, sys, time
n, port, rate = int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
msg = bytes(18)
t0 = time.perf_counter()
for k in range(n):
    if rate > 0:
        while time.perf_counter() < t0 + k / rate:
            pass
    s.sendto(msg, ("127.0.0.1", port))
print(n / (time.perf_counter() - t0))
"""


def _ingest(n: int, rate: float) -> tuple[int, float, float]:
    """Send n datagrams from another process at ``rate``/s (0: flat out); (received, rx/s, tx/s)."""
    rx = UdpReceiver("127.0.0.1", 0, rcvbuf=8 << 20)
    proc = subprocess.Popen([sys.executable, "-c", SENDER, str(n), str(rx.port), str(rate)],
                            stdout=subprocess.PIPE, text=True)
    first = last = None
    idle_after_exit = 0
    while idle_after_exit < 1000:
        got = rx.poll()
        if got is not None:
            last = time.perf_counter()
            first = first or last
        elif proc.poll() is not None:
            idle_after_exit += 1
    send_rate = float(proc.stdout.read())
    rx.close()
    elapsed = (last - first) if first and last and last > first else float("nan")
    return rx.stats.received, rx.stats.received / elapsed, send_rate


def test_bench_loopback_ingest():
    for n, rate in [(20_000, 10_000.0), (50_000, 25_000.0), (100_000, 0.0)]:
        got, rx_rate, tx_rate = _ingest(n, rate)
        print(f"\nloopback ingest at {'max' if rate == 0 else f'{rate:,.0f}/s'}: {got:,} of {n:,} received, "
              f"lost {n - got}, {rx_rate:,.0f} datagrams/s received (sender {tx_rate:,.0f}/s)")
    print("target: >= 10,000 datagrams/s without loss")
    assert got > 0


def test_bench_station_alone_no_module():
    st = Station.from_file(APPENDIX_C)
    rate = _time(st.scan, st.receiver.push)
    print(f"\nAppendix C bare station (P1 waiting for ENABLED) scans/s: {rate:,.0f}")
