"""The `l2e` command itself (l2e/cli/__init__.py): version, help with defaults, the compile notice."""

import pytest

from l2e.cli import announce_compile, main, make_parser


def test_version_names_the_installed_package(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0 and capsys.readouterr().out.startswith("l2e 0.")


def test_help_shows_defaults_once_and_not_for_options_without_one():
    parser = make_parser()
    explore = parser._subparsers._group_actions[0].choices["explore"]
    text = " ".join(explore.format_help().split())
    assert "start-pose seed (default: 0)" in text  # a zero default is still a default
    assert "(default: nf)" in text
    assert "checkpoint for --planner l2e (default" not in text  # None: nothing to show
    assert text.count("(default: the home's)") <= 1 and "(default: the home's) (default" not in text


def test_the_first_run_says_it_compiles(tmp_path, monkeypatch, capsys):
    import l2e.cli

    announce_compile("inspect")  # no simulation, no notice
    assert capsys.readouterr().err == ""
    fake = tmp_path / "cli" / "__init__.py"
    fake.parent.mkdir()
    (tmp_path / "explore").mkdir()
    monkeypatch.setattr(l2e.cli, "__file__", str(fake))  # a fresh tree: no numba cache yet
    announce_compile("explore")
    assert "compiling the map kernels" in capsys.readouterr().err
