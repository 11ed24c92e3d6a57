"""Selection against evaluation: each snapshot's margins over the best rule of each home, the
noise of a difference between snapshots, the rank correlation and the pick, and the command's
errors on bad input."""

import json
from dataclasses import asdict

import numpy as np
import pytest

from l2e.evaluation.episode import EpisodeResult
from l2e.evaluation.selection_check import (
    evaluation,
    main,
    markdown,
    paired_se,
    selection_check,
    snapshot_name,
)


def episode(home, planner, seed, area):
    return EpisodeResult(
        home=home, planner=planner, seed=seed, explored_m2=area, coverage=area / 100,
        collisions=0, sim_time_s=100.0, decisions=100, terminated=False, wall_s=1.0,
        budget_s=100.0, explorable_m2=100.0, auc=0.5,
        area_curve=[(0.0, 0.0), (100.0, area)], coverage_curve=[(0.0, 0.0), (100.0, area / 100)],
    )  # fmt: skip


SNAPS = [f"l2e@0.3:runs/r/epochs/epoch-{k:03d}.pt" for k in (10, 20, 30)]


def write(tmp_path, name, episodes):
    """An episodes.json as `l2e bench` writes it (its tables need every rule in every home; these
    inputs are sometimes meant to lack them)."""
    (tmp_path / name).mkdir(exist_ok=True)
    path = tmp_path / name / "episodes.json"
    path.write_text(json.dumps([asdict(e) for e in episodes]))
    return path


def test_snapshot_name_is_the_file_stem_pick_epoch_uses():
    assert snapshot_name(SNAPS[1]) == "epoch-020"
    assert snapshot_name("l2e") == "l2e"


def test_margins_are_over_the_best_rule_of_each_home_and_pairs_share_their_seeds():
    runs = [episode("a", "nf", s, 50.0) for s in range(2)] + [
        episode("a", "ig", s, 40.0) for s in range(2)
    ]
    runs += [episode("b", "nf", s, 20.0) for s in range(2)] + [
        episode("b", "ig", s, 40.0) for s in range(2)
    ]
    # snapshot 0: +10 % in a, -25 % in b; snapshot 1 a fixed 2 % above it in every episode
    for s in range(2):
        runs += [episode("a", SNAPS[0], s, 55.0 + s), episode("b", SNAPS[0], s, 30.0 - s)]
        runs += [episode("a", SNAPS[1], s, 56.0 + s), episode("b", SNAPS[1], s, 30.8 - s)]
    judged = evaluation(runs, SNAPS[:2], "homes")
    assert judged.margin_pct[SNAPS[0]] == pytest.approx((11.0 - 26.25) / 2)
    assert judged.margin_pct[SNAPS[1]] - judged.margin_pct[SNAPS[0]] == pytest.approx(2.0)
    # the difference is the same 2 % in every episode: no noise in it
    assert judged.paired_se_pct() == pytest.approx(0.0, abs=1e-9)


def test_a_selection_that_orders_snapshots_as_evaluation_does_correlates_and_picks_the_best(
    tmp_path,
):
    rng = np.random.default_rng(0)
    quality = {SNAPS[0]: 0.0, SNAPS[1]: 6.0, SNAPS[2]: 3.0}
    chosen = [episode(f"p{k}", s, 1000, 40 + quality[s] + rng.normal()) for k in range(20)
              for s in SNAPS]  # fmt: skip
    judged = [episode(f"h{k}", "nfig", 0, 50.0) for k in range(20)]
    judged += [episode(f"h{k}", s, 0, 48 + quality[s]) for k in range(20) for s in SNAPS]
    check = selection_check(
        {"sel": write(tmp_path, "sel", chosen)}, {"plans": write(tmp_path, "ev", judged)}
    )
    assert check.picked(check.selections[0].m2) == SNAPS[1]
    assert check.rank_correlation(check.selections[0].m2, check.evaluations[0]) == pytest.approx(
        1.0
    )
    reversed_scores = {s: -v for s, v in check.selections[0].m2.items()}
    assert check.rank_correlation(reversed_scores, check.evaluations[0]) == pytest.approx(-1.0)


def test_the_pick_epoch_means_join_by_snapshot_name_and_the_table_names_the_pick(tmp_path, capsys):
    chosen = [episode("p", s, 1000 + k, 40.0 + i) for i, s in enumerate(SNAPS) for k in range(3)]
    judged = [episode("h", "nf", k, 50.0) for k in range(3)]
    judged += [
        episode("h", s, k, 45.0 + k + (2 - i)) for i, s in enumerate(SNAPS) for k in range(3)
    ]
    pick = tmp_path / "pick_epoch.json"
    pick.write_text(json.dumps({"home": "furnished_home_2",
                                "means": {"epoch-010": 90.0, "epoch-020": 80.0, "epoch-030": 70.0}}))  # fmt: skip
    out = tmp_path / "check.md"
    argv = ["--selection", f"plans={write(tmp_path, 'sel', chosen)}",
            "--evaluation", f"homes={write(tmp_path, 'ev', judged)}",
            "--pick-epoch", str(pick), "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    table = out.read_text()
    assert table == capsys.readouterr().out
    rows = {
        line.split(" | ")[3]: line for line in table.splitlines() if line.startswith("| homes |")
    }
    # the bench's selection picks epoch-030 (the worst on evaluation), the training home epoch-010
    assert "| epoch-030 | -8.0 |" in rows["plans"]
    assert "| epoch-010 | -4.0 |" in rows["pick-epoch (furnished_home_2)"]
    assert "| -1.00 |" in rows["plans"]


def test_bad_inputs_exit_2_with_one_line(tmp_path, capsys):
    chosen = [episode("p", SNAPS[0], 1000, 40.0)]
    rules_only = [episode("h", "nf", 0, 50.0)]
    no_rules = [episode("h", SNAPS[0], 0, 50.0)]
    sel = write(tmp_path, "sel", chosen)
    assert (
        main(["--selection", f"s={sel}", "--evaluation", f"h={write(tmp_path, 'a', rules_only)}"])
        == 2
    )
    assert "no episodes of l2e@0.3" in capsys.readouterr().err
    assert (
        main(["--selection", f"s={sel}", "--evaluation", f"h={write(tmp_path, 'b', no_rules)}"])
        == 2
    )
    assert "no rule's episodes" in capsys.readouterr().err
    assert main(["--selection", f"s={write(tmp_path, 'c', rules_only)}",
                 "--evaluation", f"h={write(tmp_path, 'a', rules_only)}"]) == 2  # fmt: skip
    assert "no learned planner" in capsys.readouterr().err
    bad = tmp_path / "pick.json"
    bad.write_text("[]")
    assert main(["--selection", f"s={sel}", "--evaluation", f"h={write(tmp_path, 'd', no_rules + rules_only)}",
                 "--pick-epoch", str(bad)]) == 2  # fmt: skip
    assert "not a pick_epoch.json" in capsys.readouterr().err.strip()
    with pytest.raises(SystemExit) as exit_info:
        main(["--selection", f"s={sel}", "--evaluation", "no-equals-sign"])
    assert exit_info.value.code == 2


def test_the_selection_noise_is_paired_by_home_and_seed_not_the_spread_between_homes(tmp_path):
    # homes of very different sizes, and snapshot 1 exactly 1 m2 above snapshot 0 in each
    chosen = [episode(f"p{k}", SNAPS[0], 1000, 10.0 * k) for k in range(5)]
    chosen += [episode(f"p{k}", SNAPS[1], 1000, 10.0 * k + 1) for k in reversed(range(5))]
    judged = [episode("h", "nf", 0, 50.0), episode("h", SNAPS[0], 0, 50.0)]
    judged += [episode("h", SNAPS[1], 0, 51.0)]
    check = selection_check(
        {"sel": write(tmp_path, "sel", chosen)}, {"h": write(tmp_path, "ev", judged)}
    )
    assert check.selections[0].m2[SNAPS[1]] - check.selections[0].m2[SNAPS[0]] == pytest.approx(1.0)
    assert paired_se(check.selections[0].units) == pytest.approx(0.0, abs=1e-9)
    assert (
        "- sel: 5 episodes per snapshot; spread between snapshots 1.00 m2, paired SE of a difference 0.00 m2"
        in markdown(check)
    )


def test_every_selection_bench_must_have_played_every_snapshot(tmp_path, capsys):
    both = [episode("p", s, 1000, 40.0) for s in SNAPS[:2]]
    one = [episode("p", SNAPS[0], 1000, 40.0)]
    judged = [episode("h", "nf", 0, 50.0), *(episode("h", s, 0, 50.0) for s in SNAPS[:2])]
    argv = ["--selection", f"a={write(tmp_path, 'a', both)}", "--selection", f"b={write(tmp_path, 'b', one)}",
            "--evaluation", f"h={write(tmp_path, 'h', judged)}"]  # fmt: skip
    assert main(argv) == 2
    assert capsys.readouterr().err.strip().endswith(f"b: no episodes of {SNAPS[1]}")


def test_snapshots_played_on_other_starts_or_homes_without_rules_are_refused(tmp_path, capsys):
    chosen = [episode("p", SNAPS[0], 1000, 40.0), episode("p", SNAPS[1], 1000, 41.0)]
    uneven = [episode("h", "nf", 0, 50.0), episode("h", SNAPS[0], 0, 50.0)]
    uneven += [episode("h", SNAPS[1], 0, 50.0), episode("h", SNAPS[1], 1, 50.0)]
    no_rule_there = [episode("h", "nf", 0, 50.0)]
    no_rule_there += [episode(home, s, 0, 50.0) for home in ("h", "g") for s in SNAPS[:2]]
    sel = write(tmp_path, "sel", chosen)
    for name, judged, message in (
        (
            "u",
            uneven,
            f"{SNAPS[1]} played other homes or seeds than {SNAPS[0]} (2 episodes against 1)",
        ),
        ("r", no_rule_there, "no rule's episodes in g"),
    ):
        argv = ["--selection", f"s={sel}", "--evaluation", f"e={write(tmp_path, name, judged)}"]
        assert main(argv) == 2
        assert capsys.readouterr().err.strip().endswith(message)


def test_a_rule_missing_from_one_home_is_named(tmp_path, capsys):
    chosen = [episode("p", s, 1000, 40.0) for s in SNAPS[:2]]
    judged = [episode("h", "nf", 0, 50.0), episode("h", "ig", 0, 50.0), episode("g", "nf", 0, 50.0)]
    judged += [episode(home, s, 0, 50.0) for home in ("h", "g") for s in SNAPS[:2]]
    argv = ["--selection", f"s={write(tmp_path, 's', chosen)}",
            "--evaluation", f"e={write(tmp_path, 'e', judged)}"]  # fmt: skip
    assert main(argv) == 2
    assert capsys.readouterr().err.strip().endswith("e: ig: no episodes in g")
