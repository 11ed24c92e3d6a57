"""tools/episode_end.py: why an episode stopped short, on a real built-in home and a real episode."""

from __future__ import annotations

import re

import numpy as np

from tools.episode_end import bottleneck_clearance_m, main, time_within_of_end_s


def test_the_widest_way_between_two_rooms_is_the_corridor_joining_them():
    clearance = np.full((20, 41), 0.5)
    clearance[:, 18:23] = 0.0  # a wall between the rooms ...
    clearance[9:12, 18:23] = 0.2  # ... with a corridor through it
    width = bottleneck_clearance_m(clearance, (2, 2), (2, 38), floor_m=0.17)
    assert width is not None and 0.19 <= width < 0.2
    clearance[9:12, 20] = 0.1  # a corridor narrower than the robot: no way
    assert bottleneck_clearance_m(clearance, (2, 2), (2, 38), floor_m=0.17) is None


def test_a_short_episode_reports_its_reach_frontiers_and_the_area_left(capsys):
    assert main(["empty_home_1", "--planner", "nf", "--budget", "20"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("empty_home_1 nf seed 0: ") and "at 20 s of 20" in out
    reach = {
        name: int(cells)
        for name, cells in re.findall(r"(usual|recovery) margin \(0\.\d+ m\): (\d+) reachable", out)
    }
    assert 0 < reach["usual"] <= reach["recovery"]  # the narrower margin reaches at least as far
    left = float(re.search(r"unmapped explorable area: ([\d.]+) m2", out).group(1))
    assert left > 1.0  # 20 s do not map a home
    assert re.search(r"frontier at \(.+\) m, \d+ cells: viewpoint (yes|no)", out)
    width = re.search(r"the widest way from the start there: clearance ([\d.]+) m", out)
    assert width and float(width.group(1)) >= 0.17  # an empty home: open to the robot's body


def test_an_unknown_home_or_a_bad_budget_is_one_line_and_exit_2(capsys):
    assert main(["no_such_home"]) == 2
    assert main(["empty_home_1", "--budget", "-5"]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 2 and "no_such_home" in errors[0] and "-5" in errors[1]


def test_the_end_is_reached_where_the_coverage_comes_within_a_point_of_it():
    curve = [(0.0, 0.1), (1.0, 0.2), (2.0, 0.345), (3.0, 0.35), (4.0, 0.351), (5.0, 0.352)]
    assert time_within_of_end_s(curve) == 2.0  # the growth after it is under a point
    assert time_within_of_end_s([(0.0, 0.5), (1.0, 0.5)]) == 0.0


def test_the_episode_takes_sim_settings_and_says_when_its_coverage_neared_its_end(capsys):
    argv = ["empty_home_1", "--planner", "nf", "--budget", "12"]
    assert main([*argv, "--set", "sim.progress_along_path=true"]) == 0
    out = capsys.readouterr().out
    grew = float(re.search(r"within a point of its end at (\d+) s", out).group(1))
    assert 0 < grew <= 12
    assert main([*argv, "--set", "sim.no_such_field=1"]) == 2
    assert "no_such_field" in capsys.readouterr().err
