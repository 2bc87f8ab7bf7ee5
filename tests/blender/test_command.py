"""command: ``blender -c shading_models`` registered as Blender's command, running the
command line's entry. (The command on a file end to end: test_cli.py.)"""

from addon import cli, command


def test_register_adds_the_command_once_and_unregister_takes_it_away():
    command.register()
    try:
        assert command._handle is not None
    finally:
        command.unregister()
    assert command._handle is None
    command.unregister()  # not registered: nothing to do


def test_the_command_runs_the_command_lines_entry_with_its_arguments(monkeypatch):
    heard = []
    monkeypatch.setattr(cli, "main", lambda argv: heard.append(argv) or 3)
    assert command._run(["models", "--json"]) == 3
    assert heard == [["models", "--json"]]
    assert command.COMMAND == "shading_models"
