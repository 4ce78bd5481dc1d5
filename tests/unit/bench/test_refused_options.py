"""Options that would not test anything, or a report that cannot be written, are refused before the run."""
from __future__ import annotations

import pytest

from hil.cli import main


@pytest.mark.parametrize("opts, expect", [
    (["--stall-at", "50", "--stall-ms", "100"], "--stall-at 50: the run lasts"),
    (["--supply-drop-at", "99"], "--supply-drop-at 99: the run lasts"),
    (["--supply-bar", "1"], "--supply-bar needs --supply-drop-at"),
    (["--stall-ms", "200"], "--stall-ms needs --stall-at"),
    (["--encoder-axis", "3"], "--encoder-axis needs --encoder-fault-at"),
    (["--encoder-fault-at", "2", "--encoder-axis", "2"], "--encoder-axis 2: this platform holds that axis"),
    (["--supply-drop-at", "nan"], "--supply-drop-at nan must be a time >= 0 s"),
    (["--supply-restore-at", "3"], "--supply-restore-at needs --supply-drop-at"),
    (["--supply-drop-at", "3", "--supply-restore-at", "2"], "--supply-restore-at 2 must come after"),
    (["--ack-at", "-1"], "--ack-at -1 must be a time >= 0 s"),
    (["--ack-at", "1", "--ack-at", "60"], "--ack-at 60: the run lasts"),
])
def test_a_fault_that_cannot_happen_is_refused(opts, expect, capsys, tmp_path):
    assert main(["lap", "synthetic", "--duration", "5", "--report", str(tmp_path), *opts]) == 2
    err = capsys.readouterr().err
    assert expect in err and err.count("\n") == 1, err
    assert not (tmp_path / "report.json").exists()


def test_the_rig_refuses_a_fault_on_a_held_axis(capsys):
    assert main(["rig", "--udp-port", "0", "--easyip-port", "0", "--encoder-fault-at", "1", "--encoder-axis", "3",
                 "--duration", "5"]) == 2
    assert "--encoder-axis 3: this platform holds that axis" in capsys.readouterr().err


@pytest.mark.parametrize("command", [["lap", "synthetic"], ["step-test"],
                                     ["bench", "synthetic", "--plc", "127.0.0.1:9"]])
def test_an_unwritable_report_directory_is_found_before_the_run(command, tmp_path, capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    assert main([*command, "--report", str(blocker / "report")]) == 2
    out, err = capsys.readouterr()
    assert f"--report {blocker / 'report'}: cannot write a report there" in err and err.count("\n") == 1, err
    assert out == ""       # nothing was run (a run prints its table, the bench its virtual run first)


def test_hil_bench_without_a_plc_says_so_before_the_virtual_lap(tmp_path, capsys):
    """issue 24: with no PLC running, hil bench spent 19 s on the virtual lap before saying so. Now
    the EasyIP read comes first: one line, nothing run, no report written (a real socket on loopback
    that nobody answers)."""
    import socket
    import time

    from hil.cli import main
    quiet = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    quiet.bind(("127.0.0.1", 0))                    # bound and silent: the read times out
    try:
        t0 = time.monotonic()
        code = main(["bench", "synthetic", "--plc", "127.0.0.1:1024", "--easyip-port", str(quiet.getsockname()[1]),
                     "--allow-motion", "--report", str(tmp_path / "r")])
        took = time.monotonic() - t0
    finally:
        quiet.close()
    out, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and "is the PLC running?" in err
    assert "virtual rig run first" not in out and not (tmp_path / "r" / "virtual").exists()
    print(f"refused after {took:.1f} s")            # the read's timeout, not a lap (figure, not asserted)
