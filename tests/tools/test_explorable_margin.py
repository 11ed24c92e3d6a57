"""tools/explorable_margin.py: a home's explorable area with the robot's radius and with the
planner's inflation margin, on a real built-in home."""

from __future__ import annotations

from tools.explorable_margin import main


def test_the_inflated_count_is_no_larger_than_the_body_count(capsys):
    assert main(["empty_home_1"]) == 0
    row = capsys.readouterr().out.strip().splitlines()[-1]
    home, body_m2, inflated_m2, share = (cell.strip() for cell in row.strip("|").split("|"))
    assert home == "empty_home_1"
    assert 0 < float(inflated_m2) <= float(body_m2)
    assert 0 < float(share.rstrip(" %")) <= 100


def test_an_unknown_home_is_one_line_and_exit_2(capsys):
    assert main(["no_such_home"]) == 2
    error = capsys.readouterr().err.strip()
    assert "no_such_home" in error and len(error.splitlines()) == 1
