"""The home generator: deterministic per seed, every room reachable, furniture on or off; the
large suite."""

import numpy as np
import pytest

from l2e.sim.homegen import LARGE_HOME_CONFIG, GeneratorConfig, all_rooms_reachable, generate_home


def test_generator_is_deterministic_and_every_room_is_reachable():
    for seed in range(8):
        plan = generate_home(seed)
        assert plan == generate_home(seed)
        assert len(plan.rooms) >= 2
        assert all_rooms_reachable(plan), f"seed {seed}"
    assert generate_home(1) != generate_home(2)
    empty = generate_home(3, GeneratorConfig(furniture_per_room=(0, 0)))
    assert empty.furniture == ()


def test_unfurnished_homes_keep_their_seeds_layout():
    half = GeneratorConfig(unfurnished_probability=0.5)
    plans = {seed: generate_home(seed, half) for seed in range(12)}
    bare = [seed for seed, plan in plans.items() if plan.furniture == ()]
    assert 0 < len(bare) < 12, "about half the seeds should draw an empty home"
    for seed, plan in plans.items():
        furnished = generate_home(seed)
        assert furnished.furniture != ()
        assert (plan.walls, plan.rooms, plan.start_poses) == (
            furnished.walls,
            furnished.rooms,
            furnished.start_poses,
        )
        if seed not in bare:
            assert plan == furnished
    assert all(generate_home(s, GeneratorConfig(unfurnished_probability=1.0)).furniture == ()
               for s in range(4))  # fmt: skip
    with pytest.raises(ValueError, match="unfurnished_probability.*1.5"):
        GeneratorConfig(unfurnished_probability=1.5)


def test_the_large_suite_is_fixed_large_and_apart_from_the_training_seeds():
    from l2e.sim.home_source import LARGE_SUITE, draw_home, resolve_home
    from l2e.sim.homegen import (
        LARGE_SUITE_SEEDS,
        LARGE_TRAIN_SEED_MIN,
        large_home,
        suite_member_ok,
    )
    from l2e.sim.houseexpo import budget_for_area_s
    from l2e.sim.raster import rasterize

    assert len(LARGE_SUITE) == len(LARGE_SUITE_SEEDS) == 20
    # the suite's seeds are the first that pass, from 0 up
    assert all(suite_member_ok(generate_home(s, LARGE_HOME_CONFIG)) for s in LARGE_SUITE_SEEDS)
    home = resolve_home("large:7")
    assert home == large_home(7) and home.name == "large_7"
    area_m2 = rasterize(home).reachable_free_m2
    assert 150 <= area_m2 <= 400 and len(home.rooms) >= 8
    assert home.time_budget_s == pytest.approx(budget_for_area_s(area_m2))  # the plans' rule
    drawn = draw_home("large-train", np.random.default_rng(0))
    assert drawn.startswith("large-seed:") and int(drawn.split(":")[1]) >= LARGE_TRAIN_SEED_MIN
    for bad in ("large:20", "large:x", "large-seed:5"):
        with pytest.raises(ValueError, match=bad.split(":")[0]):
            resolve_home(bad)
