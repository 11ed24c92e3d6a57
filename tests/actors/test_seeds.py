from l2e.actors.seeds import actor_seed, episode_seed


def test_streams_of_actors_and_episodes_do_not_collide():
    seeds = {episode_seed(run, actor, episode) for run in range(3) for actor in range(8)
             for episode in range(500)}  # fmt: skip
    assert len(seeds) == 3 * 8 * 500
    assert len({actor_seed(run, actor) for run in range(3) for actor in range(64)}) == 3 * 64
