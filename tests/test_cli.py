"""The tapcore console script: its commands, their help, and a clear refusal of an unknown one."""

import pytest

from tapcore import cli


def test_usage_lists_every_command_without_history(capsys):
    assert cli.main([]) == 2 and cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    for name in cli.COMMANDS:
        assert name in out
    assert "issue" not in out


@pytest.mark.parametrize("name", sorted(cli.COMMANDS))
def test_each_command_has_help(name, capsys):
    with pytest.raises(SystemExit) as done:
        cli.main([name, "--help"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert f"tapcore {name}" in out and "issue" not in out


def test_unknown_command_is_refused(capsys):
    assert cli.main(["plot"]) == 2
    assert "unknown command 'plot'" in capsys.readouterr().err
