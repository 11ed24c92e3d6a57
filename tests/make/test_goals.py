"""The Makefile's `goals` target as make expands it (`make -n`, nothing run): where the rules'
episodes come from. A rule played under other settings than the policies would make every
margin in the goal table meaningless, so the expansion is checked, not trusted."""

import shutil
import subprocess
from pathlib import Path

import pytest

MAKEFILE = Path(__file__).parents[2] / "Makefile"
RULES = "nf,ig,nfig,rs,tour"

pytestmark = pytest.mark.skipif(shutil.which("make") is None, reason="needs GNU make")


def _benches(cwd: Path, *variables: str) -> list[str]:
    out = subprocess.run(
        ["make", "-n", "-o", "setup", "-f", str(MAKEFILE), "goals", "BIN=bin", "GOAL_RUNS=a b", *variables],
        cwd=cwd, capture_output=True, text=True, timeout=60, check=False,
    ).stdout  # fmt: skip
    # (the recursive `$(MAKE) goal-table` at the end fails here, where there is no ./Makefile:
    # only the bench lines before it are read)
    return [line for line in out.splitlines() if line.startswith("bin/l2e bench")]


def test_without_make_baselines_every_bench_plays_the_rules(tmp_path):
    benches = _benches(tmp_path)
    assert len(benches) == 6
    assert all(f"--planners {RULES},l2e:runs/a/best.pt,l2e:runs/b/best.pt" in b for b in benches)
    assert not any("--include" in b for b in benches)


def test_make_baselines_episodes_are_included_at_the_defaults(tmp_path):
    for folder in ("baselines", "baselines_plans", "baselines_large_long"):
        (tmp_path / "runs" / folder).mkdir(parents=True)
        (tmp_path / "runs" / folder / "episodes.json").write_text("[]")
    homes, _, plans, large, *_ = _benches(tmp_path)
    assert "--planners l2e:runs/a/best.pt" in homes and "--include runs/baselines/" in homes
    assert "--include runs/baselines_plans/" in plans
    # the long large-suite baselines lack IG, which is played beside the policies
    assert "--planners ig,l2e:runs/a/best.pt" in large
    assert "--include runs/baselines_large_long/" in large


def test_overrides_reach_every_bench_and_the_rules_are_played_under_them(tmp_path):
    (tmp_path / "runs" / "baselines").mkdir(parents=True)
    (tmp_path / "runs" / "baselines" / "episodes.json").write_text("[]")
    benches = _benches(tmp_path, "GOAL_SET=--set sim.progress_along_path=true")
    assert all("--set sim.progress_along_path=true" in b for b in benches)
    assert all(f"--planners {RULES}," in b for b in benches)
    assert not any("--include" in b for b in benches)


def test_rules_played_once_by_goal_rules_are_included_in_every_goal_bench(tmp_path):
    out = subprocess.run(
        ["make", "-n", "-o", "setup", "-f", str(MAKEFILE), "goal-rules", "BIN=bin",
         "GOAL_RULES=runs/r", "GOAL_SET=--set sim.progress_along_path=true"],
        cwd=tmp_path, capture_output=True, text=True, timeout=60, check=True,
    ).stdout  # fmt: skip
    played = [b for b in out.replace("&&", "\n").splitlines() if "bin/l2e bench" in b]
    goals = _benches(tmp_path, "GOAL_RULES=runs/r", "GOAL_SET=--set sim.progress_along_path=true")
    assert len(played) == len(goals) == 6
    by_name = {b.split("--out runs/goals/")[1].split()[0]: b for b in goals}
    for rules in played:
        name = rules.split("--out runs/r/")[1].split()[0]
        policies = by_name.pop(name)
        assert f"--planners {RULES} " in rules and "--set sim.progress_along_path=true" in rules
        # the policies play the same homes, seeds, budgets and sensor, and include those episodes
        assert f"--include runs/r/{name}/episodes.json" in policies
        assert "--planners l2e:runs/a/best.pt" in policies and RULES not in policies
        homes = lambda b: b.split("--planners")[0].split("bench", 1)[1].strip()  # noqa: E731
        assert homes(rules) == homes(policies)


def test_goal_rules_without_a_folder_is_refused(tmp_path):
    done = subprocess.run(["make", "-o", "setup", "-f", str(MAKEFILE), "goal-rules", "BIN=bin"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)  # fmt: skip
    assert done.returncode != 0 and "needs GOAL_RULES=FOLDER" in done.stderr


def test_a_reference_alone_is_played_without_an_empty_planner(tmp_path):
    benches = _benches(
        tmp_path, "GOAL_RUNS=", "GOAL_REFERENCE=l2e-better:x.pt", "GOAL_RULES=runs/r"
    )
    assert len(benches) == 6
    assert all("--planners l2e-better:x.pt --include" in b for b in benches)
    table = subprocess.run(
        ["make", "-n", "-o", "setup", "-f", str(MAKEFILE), "goal-table", "BIN=bin", "GOAL_RUNS=",
         "GOAL_REFERENCE=l2e-better:x.pt"],
        cwd=tmp_path, capture_output=True, text=True, timeout=60, check=True,
    ).stdout.splitlines()  # fmt: skip
    table = [line for line in table if line.startswith("bin/")]  # (under make: its directory lines)
    # no seeds' table without seeds: only the reference's
    assert (
        len(table) == 1 and "--policies l2e-better:x.pt" in table[0] and "reference.md" in table[0]
    )
