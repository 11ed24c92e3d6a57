"""`l2e inspect` on a real run's logs."""

import json

from l2e.runs.actor_loop import run_actor
from l2e.runs.learner_loop import run_learner
from tests.conftest import Running, free_port, tiny_config, wait_for


def test_inspect_summarizes_a_run(tmp_path, capsys):
    from l2e.cli import main

    config = tiny_config("inspect", free_port(), sac_env_steps=40)
    learner = Running(run_learner, config, tmp_path, False)
    actor = Running(run_actor, config, 0, tmp_path)
    wait_for(lambda: not learner.thread.is_alive(), 90, "the run to finish")
    actor.join(20)
    learner.join(5)
    assert (
        main(["inspect", str(tmp_path), "--export", "csv", "--plot", str(tmp_path / "curve.png")])
        == 0
    )
    out = capsys.readouterr().out
    assert "/actor/step" in out and "/learner/metrics" in out and "episodes" in out
    assert (tmp_path / "steps.csv").read_text().count("\n") > 40 and (
        tmp_path / "curve.png"
    ).stat().st_size > 0
    import csv

    rows = list(csv.DictReader((tmp_path / "metrics.csv").open()))
    times = [float(r["time_s"]) for r in rows]
    assert len(rows) >= 2 and times == sorted(times) and times[-1] > times[0]
    assert "losses/qf_loss" in rows[-1]
    assert "finished" in out  # the episodes table says which ones ended
    assert main(["inspect", str(tmp_path), "--episode", "0"]) == 0
    assert "episode 0: actor 0" in capsys.readouterr().out
    assert main(["inspect", str(tmp_path / "missing")]) == 2


def test_fig4_baseline_lines_are_the_baselines_on_the_training_home(tmp_path):
    from l2e.runs.inspect import _baseline_lines

    rows = [
        {"home": "furnished_home_2", "planner": "nf", "explored_m2": 80.0},
        {"home": "furnished_home_2", "planner": "nf", "explored_m2": 90.0},
        {"home": "furnished_home_2", "planner": "l2e:best.pt", "explored_m2": 99.0},
        {"home": "empty_home_1", "planner": "ig", "explored_m2": 40.0},
    ]
    path = tmp_path / "episodes.json"
    path.write_text(json.dumps(rows))
    lines = _baseline_lines(str(path), [{"home": "furnished_home_2"}])
    assert lines == {"nf": 85.0}  # other homes and learned planners are not baselines


def test_an_episode_the_run_stopped_in_is_marked_unfinished(tmp_path):
    from l2e.common.mcaplog import McapLog
    from l2e.runs.inspect import episodes_of, load_run

    log = McapLog(tmp_path / "actor-0.mcap")
    for episode, steps in ((0, 3), (1, 2)):
        for step in range(steps):
            log.write("/actor/step", {"actor_id": 0, "episode": episode, "step": step, "sim_time_s": float(step),
                                      "explored_m2": 1.0 + step, "collisions": 0, "home": "h", "policy_version": 0})  # fmt: skip
    log.write("/actor/episode", {"actor_id": 0, "episode": 0, "home": "h", "explored_m2": 3.0, "collisions": 0,
                                 "steps": 3, "policy_version": 0})  # fmt: skip
    log.close()
    episodes = episodes_of(load_run(tmp_path))
    assert [(e["episode"], e["finished"], e["steps"]) for e in episodes] == [
        (0, True, 3),
        (1, False, 2),
    ]
