"""One --cueing vocabulary and one resolver for every command (issue 24 item 3: `hil lap --cueing
3dof-tuned` was refused while `hil fidelity` took it, the lap's error listed 6dof and omitted
mpc-2dof, its --help named three modes, and a 3-DOF mode ran on the 2-DOF rig without a word)."""
from __future__ import annotations

import pytest

from hil.cli import main
from hil.cueing.mode_help import MODE_HELP
from hil.cueing.shipped_modes import shipped_modes


def test_the_help_names_every_mode_the_resolver_takes():
    assert shipped_modes()                                         # the modes and each shipped file
    import re
    words = set(re.split(r"[\s,()]+", MODE_HELP))                  # whole names, not substrings of others
    assert [m for m in shipped_modes() if m not in words] == []


@pytest.mark.parametrize("command", ["lap", "bench", "send", "cue", "fidelity"])
def test_every_cueing_option_shows_the_vocabulary(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "mpc-2dof" in help_text and "3dof-tuned" in help_text, command


@pytest.mark.parametrize("argv, expect", [
    (["--platform", "2dof", "--cueing", "3dof"], "--cueing 3dof: the mode cues the 3dof platform, not --platform 2dof"),
    (["--platform", "3dof", "--cueing", "2dof-tuned"], "cues the 2dof platform, not --platform 3dof"),
    (["--platform", "2dof", "--cueing", "6dof"], "cues the 6dof platform"),
    (["--cueing", "nosuch"], "--cueing: unknown mode 'nosuch': use one of appendix-d, 3dof, 2dof, 6dof, mpc, mpc-2dof"),
])
def test_a_lap_refuses_a_mode_that_cues_another_platform_in_one_line(argv, expect, tmp_path, capsys):
    assert main(["lap", "synthetic", *argv, "--duration", "1", "--report", str(tmp_path / "r")]) == 2
    out, err = capsys.readouterr()
    assert expect in err and err.count("\n") == 1 and out == "", err
    assert not (tmp_path / "r" / "report.json").exists()


@pytest.mark.parametrize("platform, mode", [("2dof", "appendix-d"), ("3dof", "appendix-d"), ("2dof", "2dof-tuned"),
                                            ("3dof", "3dof-tuned"), ("2dof", "mpc-2dof")])
def test_a_lap_takes_every_mode_that_cues_its_rig(platform, mode, tmp_path, capsys):
    code = main(["lap", "synthetic", "--platform", platform, "--cueing", mode, "--duration", "1",
                 "--report", str(tmp_path / "r")])
    assert code in (0, 1), capsys.readouterr().err      # it ran (a 1 s lap may FAIL on its start-up)
    assert (tmp_path / "r" / "report.json").exists()
