"""`python -m plc_emulator` arguments: bad values are refused with one line and exit 2 (issue 12, item 10)."""
from __future__ import annotations

import pytest

from plc_emulator.__main__ import main
from plc_helpers import APPENDIX_C


@pytest.mark.parametrize("args,expect", [
    (["--duration", "nan"], "must be > 0 s"),
    (["--duration", "-1"], "must be > 0 s"),
    (["--easyip-port", "70000"], "outside 0..65535"),
    (["--easyip-port", "x"], "is not a port number"),
])
def test_bad_arguments_exit_2_at_parse_time(args, expect, capsys):
    with pytest.raises(SystemExit) as exc:
        main([str(APPENDIX_C), *args])
    assert exc.value.code == 2
    assert expect in capsys.readouterr().err


@pytest.mark.parametrize("n", [-3, 99])
def test_loopback_count_outside_the_slots_is_refused_not_capped(n, capsys):
    code = main([str(APPENDIX_C), "--udp-port", "0", "--easyip-port", "0", "--loopback", str(n), "--quiet",
                 "--duration", "0.01"])
    err = capsys.readouterr().err
    assert code == 2 and f"--loopback {n} must be within 0..3" in err, err


def test_a_privileged_port_names_the_way_out(capsys):
    import os
    if os.geteuid() == 0:
        pytest.skip("running as root: a port below 1024 can be bound")
    code = main([str(APPENDIX_C), "--udp-port", "0", "--easyip-port", "995", "--quiet", "--duration", "0.01"])
    err = capsys.readouterr().err
    assert code == 2 and "--easyip-port 995" in err and "pass --easyip-port 0" in err, err
