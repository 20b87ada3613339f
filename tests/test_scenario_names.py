"""A scenario given by bare name ('ftcbed run paper-calm') is the packaged one when no such
file exists; a file of that name, or a path, is taken as it is (docs/cli.md)."""
from __future__ import annotations

from ftcbed.cli.main import main
from ftcbed.resources import scenario_file, scenarios_dir


def test_bare_names_resolve_to_the_packaged_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    packaged = scenarios_dir() / "paper-calm.yaml"
    assert scenario_file("paper-calm") == packaged
    assert scenario_file("paper-calm.yaml") == packaged
    assert str(scenario_file("no-such-scenario")) == "no-such-scenario"
    assert str(scenario_file("sub/paper-calm")) == "sub/paper-calm"     # a path stays a path
    (tmp_path / "paper-calm").write_text("name: mine\n")
    assert str(scenario_file("paper-calm")) == "paper-calm"             # a file of that name wins


def test_run_and_validate_a_bare_name_outside_the_checkout(tmp_path, monkeypatch, capsys):
    """In a folder without scenarios/, 'validate paper-calm' and 'run paper-calm' fly the
    packaged file (its name in the record); an unknown name is still 'no such file'."""
    monkeypatch.chdir(tmp_path)
    assert main(["validate", "paper-calm"]) == 0
    assert "paper-calm: ok (paper-calm: 40 s" in capsys.readouterr().out
    assert main(["run", "paper-calm", "--plant", "ideal", "--set", "duration_s=21",
                 "--out", "o", "--no-figures"]) == 0
    assert "name: paper-calm" in (tmp_path / "o" / "scenario.yaml").read_text()
    capsys.readouterr()
    assert main(["validate", "no-such-scenario"]) == 2
    assert "no-such-scenario: no such file" in capsys.readouterr().err
