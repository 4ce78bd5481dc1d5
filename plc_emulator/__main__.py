"""python -m plc_emulator PROGRAM: the bare CPX PLC in real time, I/O visible over EasyIP."""
from __future__ import annotations

import argparse
import sys

import hil_fixtures

from .arguments import duration_arg, port_arg
from .loopback import LoopbackModule
from .net.easyip_server import EasyIpServer, announce
from .net.receive import UdpReceiver
from .realtime import RealtimeLoop
from .input_error import InputError
from .receive_config import DEFAULT_FRAME_YAML, load_receive_config
from .station import Station
from .stl import parse_file


def build_parser() -> argparse.ArgumentParser:
    """Arguments of the bare emulator."""
    p = argparse.ArgumentParser(
        prog="python -m plc_emulator",
        description="Run an FST STL program (e.g. fixtures/plc/appendix_c.awl) on an emulated Festo CPX "
        "PLC in real time. Frames arrive on UDP (CFM 2); every operand is readable and writable over "
        "EasyIP. With no module in a slot, its input words keep what EasyIP last wrote, so an EasyIP "
        "client can play the CMAX. Stop with Ctrl-C.")
    p.add_argument("program", type=hil_fixtures.program,
                   help="the .awl program file, or a shipped program by name (appendix_c, three_axis, "
                   "three_axis_failsafe)")
    p.add_argument("--bind", default="127.0.0.1", help="address to bind both sockets (default 127.0.0.1)")
    p.add_argument("--udp-port", type=port_arg, default=None,
                   help="UDP port for frames (default: udp_port of the frame YAML, 1024)")
    p.add_argument("--easyip-port", type=port_arg, default=995,
                   help="EasyIP UDP port (default 995, which needs root; 0 picks a free one)")
    p.add_argument("--scan-ms", type=float, default=2.0, help="scan period in ms (default 2)")
    p.add_argument("--frame-yaml", default=str(DEFAULT_FRAME_YAML), help="frame layout (receive base, port)")
    p.add_argument("--loopback", type=int, default=0, metavar="N",
                   help="plug N ideal loopback CMAX stand-ins into slots 1..N (default 0: bare slots)")
    p.add_argument("--duration", type=duration_arg, default=float("inf"), help="stop after this many seconds")
    p.add_argument("--quiet", action="store_true", help="no status line")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns 0 after a clean stop, 2 on bad input."""
    args = build_parser().parse_args(argv)
    if not 0.1 <= args.scan_ms <= 1000:
        print(f"error: --scan-ms {args.scan_ms} must be within 0.1..1000", file=sys.stderr)
        return 2
    try:
        config = load_receive_config(args.frame_yaml)
        programs = parse_file(args.program)
    except InputError as exc:       # the program or the frame layout: file:line:col or key
        print(f"error: {exc}", file=sys.stderr)
        return 2
    port = args.udp_port if args.udp_port is not None else config.udp_port
    receiver = easyip = None
    try:
        receiver = UdpReceiver(args.bind, port, option="--udp-port")
        station = Station(programs, receiver, config)
        easyip = EasyIpServer(station.memory, args.bind, args.easyip_port, option="--easyip-port")
    except InputError as exc:   # a program that cannot be compiled, or a BindError naming the socket
        print(f"error: {exc}", file=sys.stderr)
        if receiver is not None:
            receiver.close()
        return 2
    if not 0 <= args.loopback <= len(station.slots):
        print(f"error: --loopback {args.loopback} must be within 0..{len(station.slots)} (the station's slots)",
              file=sys.stderr)
        receiver.close()
        easyip.close()
        return 2
    for k in range(1, args.loopback + 1):
        station.plug(k, LoopbackModule(keep_history=False))
    loop = RealtimeLoop(station.scan, args.scan_ms / 1000.0, [easyip])
    loop.stop_on_signals()
    announce("plc_emulator", args.program, args.bind, receiver.port, easyip.port, args.scan_ms)

    def status(t: float) -> None:
        if args.quiet:
            return
        rate = loop.stats.last_rate    # counted by the loop just before it calls this
        rs, us = receiver.stats, station.udp.stats
        print(f"t={t:7.1f}s scans/s={rate:7.0f} rx={rs.received} used={rs.delivered} superseded={rs.superseded} "
              f"rejected(truncated={us.truncated} empty={us.empty}) OW130={station.memory.word('OW130')} "
              f"overruns={loop.stats.overruns} missed={loop.stats.missed_scans} "
              f"easyip_deferred={easyip.stats.deferred_calls}{loop.behind_note()}", flush=True)

    print(loop.serve(args.duration, status, (receiver, easyip), lambda: receiver.stats.received), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
