"""A misspelt flag is refused by its command's parser, with that command's usage and the option it
most likely meant (issue 24 item 3: `hil lap --platfrom` printed the top-level usage)."""
from __future__ import annotations

import pytest

from hil.cli import main


@pytest.mark.parametrize("argv, usage, hint", [
    (["lap", "synthetic", "--platfrom", "3dof"], "usage: hil lap ", "(did you mean --platform?)"),
    (["step-test", "--axs", "2"], "usage: hil step-test ", "(did you mean --axis?)"),
    (["campaign", "example", "--out", "x", "--wrokers=2"], "usage: hil campaign ", "(did you mean --workers?)"),
])
def test_a_misspelt_flag_gets_its_commands_usage_and_the_nearest_option(argv, usage, hint, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2 and usage in err and hint in err, err
    assert "usage: hil [-h]" not in err                      # not the top level's


def test_an_unknown_word_is_named_without_a_guess(capsys):
    with pytest.raises(SystemExit):
        main(["lap", "synthetic", "surplus"])
    err = capsys.readouterr().err
    assert "hil lap: error: unrecognized arguments: surplus" in err and "did you mean" not in err


def _commands():
    import argparse

    from hil.cli import build_parser
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


@pytest.mark.parametrize("name", sorted(_commands()))
def test_every_commands_help_is_wrapped_says_its_exit_codes_and_explains_every_option(name, monkeypatch):
    """issue 24 item 3: descriptions up to 670 characters on one line, Exit: lines in some commands
    only, options without help, LAP in some commands and lap in others."""
    monkeypatch.setenv("COLUMNS", "100")
    command = _commands()[name]
    text = command.format_help()
    assert max(len(line) for line in text.splitlines()) <= 100, name
    assert "\nExit: 0 " in text, name
    for action in command._actions:
        if action.option_strings:
            assert action.help, (name, action.option_strings)
        elif action.dest != "help":
            shown = (action.metavar or action.dest).split(".")[0]        # CAMPAIGN.yaml: its suffix as typed
            assert shown.upper() == shown, (name, action.dest)


def test_an_option_before_the_command_is_the_top_levels_error(capsys):
    with pytest.raises(SystemExit):
        main(["--platform=3dof", "lap", "synthetic"])
    err = capsys.readouterr().err
    assert "usage: hil [-h]" in err and "options go after the command: hil lap" in err


def test_the_hint_is_for_the_first_misspelt_flag_wherever_it_is(capsys):
    with pytest.raises(SystemExit):
        main(["lap", "synthetic", "surplus", "--platfrom", "3dof"])
    assert "(did you mean --platform?)" in capsys.readouterr().err
