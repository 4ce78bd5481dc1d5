"""`hil safe-status`: read the fail-safe program's status word over EasyIP, and acknowledge a trip.

The words are hil.bench.safe_state's (FW200 status, FW201 acknowledgement). Reading never changes
anything on the PLC. ``--ack`` writes FW201 := 1 and waits for the program's answer: the safe
state left (no fault left: the axes take START again and, from the next datagram on, ramp back to
the frames' strokes with FW200 .10 set, then follow them with FW200 = 0), or the refusal bit (a
fault persists). An acknowledgement can put a platform back into motion, so
a non-loopback PLC needs ``--allow-motion``, as every other command that can move a rig.
"""
from __future__ import annotations

import argparse
import sys
import time

from hil.bench import safe_state as S

EXIT_OK, EXIT_FAIL, EXIT_BAD_INPUT = 0, 1, 2
POLL_S = 0.02


def _read(client) -> tuple[int, int]:
    from plc_emulator.net.easyip import TYPE_FLAG
    status, ack = client.read(TYPE_FLAG, S.STATUS_WORD, 2)
    return status, ack


def acknowledge(client, wait_s: float) -> tuple[bool, str]:
    """Write the acknowledgement and wait up to ``wait_s`` for the program's answer; (resumed, line)."""
    from plc_emulator.net.easyip import TYPE_FLAG
    before, _ = _read(client)
    if not S.bit(before, S.ACTIVE):
        return False, f"nothing to acknowledge: {S.describe(before)}"
    if not S.bit(before, S.REACHED):
        return False, f"not acknowledged: the safe state is not reached yet; {S.describe(before)}"
    client.write(TYPE_FLAG, S.ACK_WORD, [1])
    end = time.monotonic() + wait_s
    while True:
        status, ack = _read(client)
        if status == 0:
            return True, "acknowledgement taken, no fault left: the platform follows frames again"
        if status == 1 << S.RESUMING:    # taken; each axis ramps to the frames' strokes from the next frame on
            return True, ("acknowledgement taken, no fault left: the platform ramps back to the frames "
                          "(FW200 .10 until every axis follows them)")
        if ack == 0 and S.bit(status, S.REFUSED) and not S.bit(status, S.RESUMING):
            return False, f"acknowledgement refused: {S.describe(status)}"
        if time.monotonic() > end:
            if ack:      # withdrawn: an acknowledgement must never be left to resume motion later
                client.write(TYPE_FLAG, S.ACK_WORD, [0])
            why = "not taken, withdrawn" if ack else "no answer from the program"
            return False, f"after {wait_s:g} s: {why}; {S.describe(status)}"
        time.sleep(POLL_S)


def cmd_safe_status(args) -> int:
    """Print the status word; with --ack, acknowledge and report the program's answer."""
    from hil.cueing.sender import TargetRefused, check_target, parse_target
    from plc_emulator.input_error import InputError
    from plc_emulator.net.easyip_server import EasyIpClient
    import math
    if not math.isfinite(args.timeout) or not math.isfinite(args.wait):
        print("hil: --timeout and --wait take a finite number of seconds", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        addr = check_target(parse_target(args.plc)[0], args.allow_motion or not args.ack)
    except (TargetRefused, InputError) as exc:
        print(f"hil: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    client = None
    try:     # the socket itself may fail (no route to the PLC's network): the same one line
        client = EasyIpClient(addr, args.easyip_port, timeout_s=args.timeout)
        status, _ = _read(client)
        print(f"{addr}:{args.easyip_port}: {S.describe(status)}")
        if not args.ack:
            return EXIT_OK
        resumed, line = acknowledge(client, args.wait)
        print(line)
        return EXIT_OK if resumed else EXIT_FAIL
    except (OSError, RuntimeError) as exc:
        print(f"hil: FAIL: no EasyIP answer from {addr}:{args.easyip_port} ({exc}); is the PLC running "
              "the fail-safe program?", file=sys.stderr)
        return EXIT_FAIL
    finally:
        if client is not None:
            client.close()


def register(sub) -> None:
    """Add `hil safe-status`."""
    from plc_emulator.arguments import duration_arg, port_arg
    p = sub.add_parser("safe-status", help="read (and acknowledge) the fail-safe program's status over EasyIP",
                       description="Reads FW200, the status word of fixtures/plc/three_axis_failsafe.awl, over "
                       "EasyIP and prints what it says (normal operation, or the safe state with its causes). "
                       "--ack writes FW201 := 1, the operator's acknowledgement, and waits for the program: "
                       "resumed (exit 0) or refused because a fault persists (exit 1). Acknowledging a "
                       "non-loopback PLC needs --allow-motion.\n"
                       "Exit: 0 read (and resumed with --ack), 1 refused or no EasyIP answer, 2 bad input.",
                       formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--plc", default="127.0.0.1", metavar="HOST[:PORT]",
                   help="the PLC, as in hil send and hil bench; PORT, its frame port, is accepted and not used: "
                   "the status is read over EasyIP on --easyip-port")
    p.add_argument("--easyip-port", type=port_arg, default=995, help="the PLC's EasyIP port")
    p.add_argument("--ack", action="store_true", help="acknowledge the trip (FW201 := 1) and wait for the answer")
    p.add_argument("--wait", type=duration_arg, default=2.0, metavar="S", help="how long --ack waits for the answer")
    p.add_argument("--timeout", type=duration_arg, default=1.0, metavar="S", help="EasyIP read timeout")
    p.add_argument("--allow-motion", action="store_true",
                   help="allow --ack on a non-loopback PLC: it can put a rig back into motion")
    p.set_defaults(func=cmd_safe_status)
