"""run_episode: an episode with any planner, its area curve, and the env evaluation builds."""

from l2e.evaluation.episode import evaluation_env, run_episode
from l2e.evaluation.planners import make_planner


def test_an_episode_records_a_growing_area_curve_to_its_end():
    env = evaluation_env("empty_home_1")
    result = run_episode(env, "nf", seed=2)
    times = [t for t, _ in result.area_curve]
    areas = [a for _, a in result.area_curve]
    assert len(result.area_curve) == result.decisions + 1
    assert times == sorted(times) and areas == sorted(areas)
    assert areas[-1] == result.explored_m2 and result.sim_time_s == times[-1]
    assert "area_curve" not in result.summary() and result.summary()["planner"] == "nf"


def test_evaluation_renders_at_the_learned_planners_training_size():
    planner = make_planner("l2e")
    env = evaluation_env("furnished_home_1", planner=planner)
    assert env.config.state.image_size_px == planner.image_size_px
    assert (
        env.config.home == "furnished_home_1"
        and evaluation_env("empty_home_1").config.state.image_size_px == 224
    )


def test_rules_are_evaluated_without_computing_a_state_they_never_read():
    from dataclasses import replace as with_changes

    from l2e.evaluation.episode import evaluation_env
    from l2e.evaluation.planners import make_planner
    from l2e.sim.env import SimConfig

    config = SimConfig(time_budget_s=30.0)
    for spec in ("nfig", "tour"):
        blind = evaluation_env("furnished_home_1", config, make_planner(spec))
        assert not blind.config.observe
        observed = evaluation_env("furnished_home_1", with_changes(config, observe=True))
        a, b = run_episode(blind, spec, 3), run_episode(observed, spec, 3)
        assert a.area_curve == b.area_curve and a.explored_m2 == b.explored_m2  # the same episode
        observation, _ = blind.reset(seed=3)
        assert not observation["image"].any() and not observation["viewpoints"].any()
        assert observation["action_mask"].sum() == len(blind.decision.viewpoints) > 0
