"""Which scan loop a lock-step run takes: the compiled loop (the default) or the interpreted reference.

``hil lap --loop`` / ``hil step-test --loop`` set the process default (:func:`select_loop`);
``run_lockstep(loop=...)`` and ``VirtualRig(loop=...)`` choose per run and per rig. A compiled
request the compiled loop cannot serve falls back to the interpreted loop with the reason, which
the run's metadata (and so report.json) carry as ``loop_fallback``.
"""
from __future__ import annotations

from hil.bench.compiled_loop import LOOPS, unsupported_reason
from hil.bench.compiled_run import unknown_fields
from plc_emulator.input_error import InputError

#: the loop a run takes when neither run_lockstep's ``loop`` nor the rig's ``loop`` says
_DEFAULT_LOOP = ["compiled"]


def select_loop(loop: str | None) -> None:
    """Set the process-wide default loop of lock-step runs ("compiled" or "interpreted"; None: keep)."""
    if loop is None:
        return
    if loop not in LOOPS:
        raise InputError(f"loop must be one of {', '.join(LOOPS)}, got {loop!r}")
    _DEFAULT_LOOP[0] = loop


def choose_loop(rig, loop: str | None = None, row_fields: tuple[str, ...] = ()) -> tuple[str, str | None]:
    """(the loop a run of ``rig`` takes, why it is not the one asked for, or None).

    ``loop`` (else the rig's ``loop``, else the process default) asks for "compiled" or
    "interpreted"; ``row_fields`` are the fields the run's tape records
    (hil.bench.lockstep._Tape.ROW_FIELDS). A compiled request the compiled loop cannot serve
    (hil.bench.compiled_loop.unsupported_reason, a tape field it does not record) falls back to
    the interpreted loop, the reference, and says why.
    """
    loop = loop or getattr(rig, "loop", None) or _DEFAULT_LOOP[0]
    if loop not in LOOPS:
        raise InputError(f"loop must be one of {', '.join(LOOPS)}, got {loop!r}")
    if loop == "interpreted":
        return loop, None
    unknown = unknown_fields(tuple(row_fields))
    reason = unsupported_reason(rig) or (f"the tape fields {', '.join(unknown)} are not recorded by the compiled "
                                         "loop" if unknown else None)
    return ("interpreted", reason) if reason else ("compiled", None)
