import json
import math
import warnings

import gymnasium
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

import l2e  # noqa: F401  (registers l2e/Explore-v0)
from l2e.evaluation.episode import run_episode
from l2e.explore.explorer import ExplorerConfig
from l2e.explore.navigation import NavigationConfig, extract_path
from l2e.explore.state import POSITION_COLUMNS, ROBOT_PX, VIEWPOINT_PX, StateConfig, to_rgb
from l2e.explore.viewpoints import ViewpointConfig, line_of_sight
from l2e.sim.env import ExplorationEnv, SimConfig
from l2e.sim.homes import BUILTIN_HOMES

SMALL = StateConfig(image_size_px=48)


@pytest.mark.parametrize(
    "config",
    [
        SimConfig(state=SMALL),
        SimConfig(
            state=SMALL, sensor_profile="lidar", viewpoints=ViewpointConfig(max_viewpoints=2)
        ),
    ],
    ids=["default", "lidar-k2"],
)
def test_check_env_passes(config):
    check_env(ExplorationEnv(config), skip_render_check=True)


def test_registered_and_observation_layout():
    env = gymnasium.make("l2e/Explore-v0", config=SimConfig(home="empty_home_1", state=SMALL))
    observation, info = env.reset(seed=1)
    assert observation["image"].shape == (1, 48, 48) and observation["image"].dtype == np.uint8
    assert to_rgb(observation["image"][0]).shape == (48, 48, 3)
    mask = observation["action_mask"]
    n = int(mask.sum())
    assert n == info["num_viewpoints"] > 0 and mask[:n].all() and not mask[n:].any()
    assert not observation["viewpoints"][n:].any()
    assert set(info) >= {"explored_m2", "coverage", "collisions", "sim_time_s"}
    env.close()


def test_masked_action_raises_a_clear_error():
    env = ExplorationEnv(SimConfig(home="empty_home_1", state=SMALL))
    observation, _ = env.reset(seed=0)
    masked = int(observation["action_mask"].sum())
    with pytest.raises(ValueError, match=f"action {masked} is masked"):
        env.step(masked)


def _rollout(seed):
    env = ExplorationEnv(SimConfig(home="furnished_home_2", state=SMALL))
    observation, _ = env.reset(seed=seed)
    frames = []
    for _ in range(15):
        action = int(np.flatnonzero(observation["action_mask"])[-1])  # farthest viewpoint
        observation, reward, terminated, truncated, _ = env.step(action)
        frames.append((observation["image"].copy(), reward, env.world.robot.pose))
        if terminated or truncated:
            break
    return frames


def test_same_seed_same_episode():
    first, again, other = _rollout(5), _rollout(5), _rollout(6)
    assert len(first) == len(again)
    for (a, ra, pa), (b, rb, pb) in zip(first, again, strict=True):
        assert ra == rb and pa == pb and np.array_equal(a, b)
    assert [f[2] for f in other] != [f[2] for f in first]


def test_reward_is_explored_gain_and_viewpoints_are_reachable_and_see_their_frontier():
    env = ExplorationEnv(SimConfig(home="furnished_home_1", state=SMALL, time_budget_s=40))
    observation, info = env.reset(seed=2)
    explored = info["explored_m2"]
    truncated = False
    while not truncated:
        for v in env.decision.viewpoints:
            assert extract_path(env.decision.field, v.ij) is not None
            assert line_of_sight(env.grid.data, *v.ij, *v.midpoint_ij)
            assert env.grid.navigable()[v.ij]
        observation, reward, terminated, truncated, info = env.step(0)
        assert reward == pytest.approx(info["explored_m2"] - explored) and reward >= 0
        explored = info["explored_m2"]
        assert not terminated
    assert info["sim_time_s"] == pytest.approx(40)


@pytest.mark.parametrize("home", list(BUILTIN_HOMES))
def test_baselines_never_collide(home):
    """NF's episodes are in test_full_coverage_with_unlimited_budget: played to the end, longer."""
    env = ExplorationEnv(SimConfig(home=home, state=SMALL))
    for planner in ("ig", "nfig", "rs"):
        result = run_episode(env, planner, seed=3)
        assert result.collisions == 0, planner
        assert result.explored_m2 > 20


@pytest.mark.parametrize("home", list(BUILTIN_HOMES))
def test_full_coverage_with_unlimited_budget(home):
    env = ExplorationEnv(SimConfig(home=home, state=SMALL, time_budget_s=3000))
    result = run_episode(env, "nf", seed=1)
    assert result.terminated and result.collisions == 0
    assert result.coverage >= 0.95
    # coverage's denominator, the explorable area, is computed from the world alone; a complete
    # run maps no free cell outside it (it is no underestimate) and nearly all of it
    from l2e.explore.grid import FREE

    assert not ((env.grid.data == FREE) & env.raster.free & ~env.explorable()).any()
    assert result.explorable_m2 <= env.raster.reachable_free_m2 + 1e-9


def test_training_envs_leave_coverage_out_of_each_steps_info():
    env = ExplorationEnv(SimConfig(home="empty_home_1", state=SMALL, coverage_every_step=False))
    _, info = env.reset(seed=0)
    *_, info = env.step(0)
    assert "coverage" not in info and "explored_m2" in info
    assert 0 < env.coverage() < 1  # still there when asked


@pytest.mark.parametrize(
    "field, applied",
    [
        # the approach measured along the path, not in a straight line
        ("progress_along_path", lambda env: env.explorer.config.progress_along_path),
        # a goal returned to before the map grows keeps its stuck clock
        ("keep_returned_goal_clocks", lambda env: env.explorer.clocks.keep_returned),
    ],
)
def test_the_stuck_clock_rules_reach_the_explorer_as_the_config_says(field, applied):
    for on in (False, True):
        env = ExplorationEnv(SimConfig(home="empty_home_1", state=SMALL, **{field: on}))
        env.reset(seed=0)
        assert applied(env) is on
    # the kept goal clocks on since 2026-12-25, the approach along the path off; the environment's
    # default is the explorer's, so the library and the env agree
    default = field == "keep_returned_goal_clocks"
    assert getattr(SimConfig(), field) is default
    assert getattr(ExplorerConfig(robot_radius_m=0.17, max_speed_mps=0.5,
                                  max_angular_speed_radps=0.8), field) is default  # fmt: skip


def test_budget_scale_shortens_the_episode_and_rejects_nonsense():
    env = ExplorationEnv(SimConfig(home="empty_home_1", state=SMALL, time_budget_scale=0.25))
    result = run_episode(env, "nf", seed=0)  # empty_home_1's budget is 60 s
    assert result.sim_time_s == pytest.approx(15.0) and not result.terminated
    with pytest.raises(ValueError, match="time_budget_scale must be positive, got -1"):
        SimConfig(time_budget_scale=-1)


def test_the_chosen_goal_is_marked_in_the_next_state():
    from l2e.explore.state import VIEWPOINT_FEATURE_NAMES

    is_goal = VIEWPOINT_FEATURE_NAMES.index("is current goal")
    env = ExplorationEnv(SimConfig(home="furnished_home_1", state=SMALL))
    observation, _ = env.reset(seed=3)
    assert not observation["viewpoints"][:, is_goal].any()  # nothing chosen yet
    marked = 0
    for _ in range(10):
        n = int(observation["action_mask"].sum())
        action = n - 1  # the farthest viewpoint: it stays a goal for several decisions
        chosen = env.decision.viewpoints[action].xy_m
        observation, _, terminated, truncated, _ = env.step(action)
        flags = observation["viewpoints"][:, is_goal]
        assert flags.sum() <= 1
        if flags.any():
            marked += 1
            k = int(flags.argmax())
            assert np.hypot(*np.subtract(env.decision.viewpoints[k].xy_m, chosen)) <= 0.75
            assert observation["viewpoints"][k, is_goal + 1] <= 0.75 / 5.0
        if terminated or truncated:
            break
    assert marked >= 5


def test_switch_penalty_is_paid_only_for_leaving_a_live_goal():
    from l2e.explore.state import VIEWPOINT_FEATURE_NAMES

    is_goal = VIEWPOINT_FEATURE_NAMES.index("is current goal")
    config = SimConfig(home="furnished_home_1", state=SMALL, switch_penalty_m2=0.5)
    env = ExplorationEnv(config)
    observation, info = env.reset(seed=3)
    rng = np.random.default_rng(0)
    kept = switched = 0
    for _ in range(40):
        n = int(observation["action_mask"].sum())
        action = int(rng.integers(n))
        goal = np.flatnonzero(observation["viewpoints"][:, is_goal])
        explored, switches = info["explored_m2"], info["goal_switches"]
        observation, reward, terminated, truncated, info = env.step(action)
        leaves = len(goal) == 1 and goal[0] != action
        assert reward == pytest.approx(info["explored_m2"] - explored - 0.5 * leaves, abs=1e-9)
        assert info["goal_switches"] == switches + leaves
        kept, switched = kept + (len(goal) == 1 and not leaves), switched + leaves
        if terminated or truncated:
            break
    assert kept and switched  # both cases were seen
    with pytest.raises(ValueError, match="switch_penalty_m2"):
        SimConfig(switch_penalty_m2=-1.0)


def test_the_nfig_pick_is_marked_in_the_state():
    from l2e.explore.state import VIEWPOINT_FEATURE_NAMES

    is_pick = VIEWPOINT_FEATURE_NAMES.index("is NF+IG pick")
    gap = VIEWPOINT_FEATURE_NAMES.index("(NF+IG score - best) m / 5")
    env = ExplorationEnv(SimConfig(home="furnished_home_2", state=SMALL))
    observation, _ = env.reset(seed=1)
    picks = []
    for _ in range(8):
        n = int(observation["action_mask"].sum())
        # NF+IG by hand: 10 m of travel per metre of frontier (5 cm cells)
        scores = [10.0 * v.frontier_size * 0.05 - v.distance_m for v in env.decision.viewpoints]
        pick = int(np.argmax(scores))
        picks.append(pick)
        features = observation["viewpoints"][:n]
        assert np.flatnonzero(features[:, is_pick]).tolist() == [pick]
        assert features[pick, gap] == 0 and (features[:, gap] <= 0).all()
        observation, _, terminated, truncated, _ = env.step(0)  # nearest: NF, not NF+IG
        if terminated or truncated:
            break
    assert any(picks)  # NF+IG and NF disagree somewhere, so the feature is not just slot 0


def test_the_lookahead_features_match_the_viewpoints_and_the_path():
    from l2e.explore.state import VIEWPOINT_FEATURE_NAMES as NAMES

    isolation, near = (
        NAMES.index("m to the nearest other viewpoint / 5"),
        NAMES.index("other viewpoints within 3 m / 5"),
    )
    tour, hover = NAMES.index("(D + next - best) m / 5"), NAMES.index("s spent within 2 m / 30")
    env = ExplorationEnv(SimConfig(home="furnished_home_2", state=SMALL))
    observation, _ = env.reset(seed=2)
    seen_hover = seen_crowd = False
    for _ in range(12):
        viewpoints = env.decision.viewpoints
        features = observation["viewpoints"][: len(viewpoints)]
        xy = np.array([v.xy_m for v in viewpoints])
        path = np.array(env.trajectory)[:, :2]
        for k in range(len(viewpoints)):
            others = np.delete(np.linalg.norm(xy - xy[k], axis=1), k)
            nearest = min(others.min(), 10.0) if len(others) else 10.0
            assert features[k, isolation] == pytest.approx(nearest / 5, abs=1e-5)
            assert features[k, near] == pytest.approx((others <= 3.0).sum() / 5, abs=1e-6)
            # about as many seconds as the 10 Hz path spends within 2 m (sampled every 0.5 s)
            seconds = (np.linalg.norm(path - xy[k], axis=1) <= 2.0).sum() * 0.1
            assert abs(features[k, hover] * 30 - seconds) <= 2.0
            seen_hover |= seconds > 2
            seen_crowd |= (others <= 3.0).sum() > 0
        # the position columns point at the viewpoint's disk in the image
        size = observation["image"].shape[1]
        pixels = (features[:, POSITION_COLUMNS] * size).astype(int)
        under = observation["image"][0, pixels[:, 0], pixels[:, 1]]
        assert np.isin(under, [VIEWPOINT_PX, ROBOT_PX]).all()  # the robot's disk is drawn last
        two_step = np.array([v.distance_m for v in viewpoints]) + features[:, isolation] * 5
        assert features[:, tour] * 5 == pytest.approx(two_step - two_step.min(), abs=1e-4)
        observation, _, terminated, truncated, _ = env.step(0)
        if terminated or truncated:
            break
    assert seen_hover and seen_crowd  # both features took values other than 0


def test_the_robots_path_is_marked_in_the_image_only_when_asked():
    from l2e.explore.state import PALETTE_MASK, PALETTE_RGB, PATH_BIT, PATH_TINT_RGB

    plain = ExplorationEnv(SimConfig(home="furnished_home_1", state=SMALL))
    marked = ExplorationEnv(
        SimConfig(home="furnished_home_1", state=StateConfig(image_size_px=48, path_in_image=True))
    )
    (a, _), (b, _) = plain.reset(seed=5), marked.reset(seed=5)
    for _ in range(15):
        (a, *_), (b, *_) = plain.step(0), marked.step(0)
    a, b = {"image": a["image"][0]}, {**b, "image": b["image"][0]}  # the one channel
    assert not (a["image"] & PATH_BIT).any()
    assert marked.observation_space["image"].contains(b["image"][None])
    np.testing.assert_array_equal(b["image"] & PALETTE_MASK, a["image"])  # same map
    on_path = (b["image"] & PATH_BIT) > 0
    # every pixel the robot passed through is marked, and nothing far from its path
    grid, scale = marked.grid, 48 / max(marked.grid.shape)
    cells = np.array([grid.xy_to_ij(x, y) for x, y, _ in marked.trajectory])
    assert (
        on_path[(cells[:, 0] * scale).astype(int), (cells[:, 1] * scale).astype(int)].mean() > 0.9
    )
    assert 5 <= on_path.sum() <= len(marked.trajectory)
    rgb = to_rgb(b["image"])
    i, j = np.argwhere(on_path)[0]
    expected = (PALETTE_RGB[b["image"][i, j] & PALETTE_MASK].astype(int) + PATH_TINT_RGB) // 2
    np.testing.assert_array_equal(rgb[i, j], expected)


def _narrow_door_plan(tmp_path, gap_m: float) -> str:
    """A 2 x 2 m room whose only way out is a 0.3 m deep doorway into a 3.7 x 4 m room; the
    outline's walls are 5 cm thick, so the opening is `gap_m` - 5 cm wide."""
    y0, y1 = 1.0, 1.0 + gap_m
    corners = [(0, 0), (2, 0), (2, y0), (2.3, y0), (2.3, 0), (6, 0), (6, 4), (2.3, 4), (2.3, y1)]
    corners += [(2, y1), (2, 2), (0, 2)]
    path = tmp_path / "narrow_door.json"
    path.write_text(json.dumps({"id": "narrow_door", "verts": [[x, -y] for x, y in corners]}))
    return str(path)


def _nearest_first_episode(env: ExplorationEnv, start_pose) -> tuple[dict, int]:
    env.reset(seed=0, options={"start_pose": start_pose})
    done, recovering_steps = False, 0
    while not done:
        _, _, terminated, truncated, info = env.step(0)  # the nearest viewpoint: NF
        done = terminated or truncated
        recovering_steps += info["recovering"]
    return info, recovering_steps


def test_a_doorway_narrower_than_the_inflated_robot_is_passed_with_the_recovery_margin(tmp_path):
    """A 0.5 m opening: the usual 0.25 m inflation closes it once both jambs are mapped, and the
    robot, which fits (0.34 m), would stop in the first room with frontiers left beyond it."""
    home = _narrow_door_plan(tmp_path, gap_m=0.55)
    start = (0.6, 1.0, math.pi)
    results = {}
    for margin in (0.08, 0.05):  # 0.08 = the inflation margin: recovery off
        env = ExplorationEnv(
            SimConfig(home=home, navigation=NavigationConfig(recovery_margin_m=margin))
        )
        results[margin] = _nearest_first_episode(env, start)
    (trapped, never), (recovered, steps) = results[0.08], results[0.05]
    assert never == 0 and steps > 0
    assert trapped["explored_m2"] < 14.0  # the first room and what the doorway shows
    assert recovered["explored_m2"] > trapped["explored_m2"] + 4.0
    assert trapped["collisions"] == recovered["collisions"] == 0


def test_a_recovery_or_traversed_margin_above_the_inflation_margin_is_refused():
    with pytest.raises(ValueError, match="recovery_margin_m"):
        NavigationConfig(recovery_margin_m=0.1)
    with pytest.raises(ValueError, match="traversed_margin_m .* got 0.09"):
        NavigationConfig(traversed_margin_m=0.09)


def test_import_l2e_registers_the_env_and_rgb_rendering_works():
    import subprocess
    import sys

    script = ("import gymnasium as gym, l2e; env = gym.make('l2e/Explore-v0', home='empty_home_1', "
              "render_mode='rgb_array'); env.reset(seed=0); print(*env.render().shape)")  # fmt: skip
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-3:] == [
        "448",
        "448",
        "3",
    ]  # the 224 px image doubled: at least 256 px


def test_render_modes_and_action_masks():
    with pytest.raises(ValueError, match="render_mode 'video'"):
        ExplorationEnv(render_mode="video")
    assert ExplorationEnv(SimConfig(home="empty_home_1", state=SMALL)).render() is None
    env = ExplorationEnv(SimConfig(home="empty_home_1", state=SMALL), render_mode="rgb_array")
    observation, info = env.reset(seed=2)
    frame = env.render()
    assert frame.shape == (288, 288, 3) and frame.dtype == np.uint8  # 48 px x 6
    assert np.array_equal(frame[::6, ::6], to_rgb(observation["image"][0]))
    masks = env.action_masks()
    assert masks.dtype == bool and np.array_equal(masks, observation["action_mask"] == 1)
    assert masks.sum() == info["num_viewpoints"]


def test_vector_envs_keep_the_mask_and_sample_valid_actions():
    from gymnasium.vector import SyncVectorEnv

    envs = SyncVectorEnv(
        [
            lambda: gymnasium.make(
                "l2e/Explore-v0", config=SimConfig(home="empty_home_1", state=SMALL)
            )
        ]
        * 2
    )
    observations, infos = envs.reset(seed=[0, 1])
    assert observations["image"].shape == (2, 1, 48, 48) and observations["action_mask"].shape == (
        2,
        32,
    )
    for _ in range(3):
        # the batched space is a MultiDiscrete: each sub-env's mask goes with the sample
        actions = envs.action_space.sample(mask=tuple(observations["action_mask"]))
        assert all(observations["action_mask"][k, a] == 1 for k, a in enumerate(actions))
        observations, *_ = envs.step(actions)
    envs.close()


def test_maskable_ppo_trains_on_the_registered_env():
    """sb3-contrib's MaskablePPO through gym.make's standard wrappers and SB3's VecEnv: its
    env checker passes, the image goes to its CNN, and a few updates run on masked actions."""
    from sb3_contrib import MaskablePPO
    from stable_baselines3.common.env_checker import check_env as sb3_check_env
    from stable_baselines3.common.preprocessing import is_image_space

    def make():
        return gymnasium.make(
            "l2e/Explore-v0", config=SimConfig(home="empty_home_1", state=SMALL, time_budget_s=20.0)
        )

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(make().unwrapped)
    # the viewpoints are a set of feature rows (K, 24), kept 2-D on purpose (SB3 flattens them);
    # nothing else may warn: no missing channel axis, no odd image bounds, no mask trouble
    others = [str(w.message) for w in caught if "observation viewpoints" not in str(w.message)]
    assert others == []
    assert is_image_space(make().observation_space["image"])
    torch.set_num_threads(1)
    model = MaskablePPO(
        "MultiInputPolicy", make(), n_steps=32, batch_size=16, n_epochs=1, seed=0, verbose=0
    )
    assert type(model.policy.features_extractor.extractors["image"]).__name__ == "NatureCNN"
    model.learn(total_timesteps=64)
    assert model.num_timesteps >= 64
