"""tools/pick_recheck.py: N of l2e-hold/N by the mean area ratio to holding, each home the same."""

from __future__ import annotations

import json

from tools.pick_recheck import main, mean_ratios, recheck_of


def _episodes(path, rows):
    path.write_text(json.dumps([{"home": h, "planner": p, "explored_m2": a} for h, p, a in rows]))
    return path


def test_each_home_weighs_the_same_and_the_best_ratio_is_picked(tmp_path, capsys):
    plans = _episodes(tmp_path / "plans.json", [
        ("a", "l2e-hold:x.pt", 10.0), ("a", "l2e-hold/3:x.pt", 12.0), ("a", "l2e-hold/5:x.pt", 11.0),
        ("b", "l2e-hold:x.pt", 20.0), ("b", "l2e-hold/3:x.pt", 20.0), ("b", "l2e-hold/5:x.pt", 22.0),
        ("b", "nfig", 99.0),  # a rule: not a candidate
    ])  # fmt: skip
    home = _episodes(tmp_path / "home.json", [
        ("h", "l2e-hold:x.pt", 50.0), ("h", "l2e-hold:x.pt", 30.0),  # two seeds: mean 40
        ("h", "l2e-hold/3:x.pt", 36.0), ("h", "l2e-hold/5:x.pt", 44.0),
    ])  # fmt: skip
    means = mean_ratios([plans, home])
    assert means["hold"] == 1.0
    assert abs(means["3"] - (1.2 + 1.0 + 0.9) / 3) < 1e-12
    assert abs(means["5"] - (1.1 + 1.1 + 1.1) / 3) < 1e-12
    assert main([str(plans), str(home)]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1] == "5"


def test_the_planner_names_it_reads():
    assert recheck_of("l2e-hold/10@0.5:runs/a/best.pt") == "10"
    assert recheck_of("l2e-hold:runs/a/best.pt") == "hold"
    assert recheck_of("l2e:runs/a/best.pt") is None and recheck_of("tour") is None


def test_a_home_without_plain_holding_is_one_line_and_exit_2(tmp_path, capsys):
    bad = _episodes(tmp_path / "bad.json", [("a", "l2e-hold/3:x.pt", 12.0)])
    assert main([str(bad)]) == 2
    error = capsys.readouterr().err.strip()
    assert error.startswith("pick_recheck:") and "has no l2e-hold episode" in error
    assert len(error.splitlines()) == 1
