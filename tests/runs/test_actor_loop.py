"""Actors and the learner they meet: late actors, a learner started afresh."""

from l2e.common.mcaplog import read_messages
from l2e.common.messages import decode_weights
from l2e.common.transport import Keys, TransportConfig, open_session
from l2e.runs.actor_loop import run_actor
from l2e.runs.learner_loop import run_learner
from tests.conftest import Running, free_port, stop_all, tiny_config, wait_for


def test_late_actor_gets_current_weights_at_once(tmp_path):
    port = free_port()
    config = tiny_config("late", port, sac_env_steps=100_000)
    learner = Running(run_learner, config, tmp_path, False)
    first = Running(run_actor, config, 0, tmp_path)
    keys = Keys("late")
    session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    try:

        def current_version():
            replies = list(session.get(keys.weights, timeout=2.0))
            return (
                decode_weights(replies[0].ok.payload.to_bytes()).version
                if replies and replies[0].ok
                else 0
            )

        wait_for(lambda: current_version() >= 3, 90, "weights version 3")
        late = Running(run_actor, config, 1, tmp_path / "late")
        log = tmp_path / "late" / "actor-1.mcap"

        def steps():
            if not log.is_file():
                return []
            return [r for t, _, r in read_messages(log).messages if t == "/actor/step"]

        wait_for(lambda: steps(), 60, "the late actor's first logged steps")
        late.join(20)
        steps = steps()
        assert (
            steps and steps[0]["policy_version"] >= 3
        )  # acted with learned weights from its first step
    finally:
        session.close()
        first.join(20)
        learner.join(20)


def _served(run_dir) -> dict[int, str]:
    log = read_messages(run_dir / "learner.mcap").messages
    return {r["version"]: r["digest"] for t, _, r in log if t == "/learner/weights"}


def test_a_fresh_learner_gets_demonstrations_from_an_actor_that_kept_running(tmp_path):
    """The actor holds weights of the first learner; a second learner without --resume starts in
    behaviour cloning: the actor must demonstrate again, and then act with the new weights."""
    port = free_port()
    config = tiny_config("fresh", port, sac_env_steps=100_000)
    first = Running(run_learner, config, tmp_path / "first", False)
    actor = Running(run_actor, config, 0, tmp_path / "actor")
    loops = [actor, first]
    try:
        wait_for(lambda: (tmp_path / "first" / "learner.mcap").is_file() and len(_served(tmp_path / "first")) >= 3,
                 90, "the first learner's weights")  # fmt: skip
        first.join(20)
        second = Running(run_learner, config, tmp_path / "second", False)  # fresh: BC again
        loops.append(second)
        wait_for(lambda: (tmp_path / "second" / "learner.mcap").is_file() and len(_served(tmp_path / "second")) >= 2,
                 90, "the second learner to clone and train")  # fmt: skip
        second.join(20)
        actor.join(20)
    finally:
        stop_all(loops)  # whatever failed, no loop outlives the test
    held = [r for t, _, r in read_messages(tmp_path / "actor" / "actor-0.mcap").messages
            if t == "/actor/weights"]  # fmt: skip
    first_digests, second_digests = _served(tmp_path / "first"), _served(tmp_path / "second")
    # the actor's last weights are the second learner's, version for version
    assert held[-1]["digest"] == second_digests[held[-1]["version"]]
    assert held[-1]["digest"] not in first_digests.values()
