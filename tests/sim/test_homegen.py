"""The home generator: deterministic per seed, every room reachable, furniture on or off."""

import pytest

from l2e.sim.homegen import GeneratorConfig, all_rooms_reachable, generate_home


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
