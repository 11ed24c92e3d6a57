"""Actors and the learner they meet: late actors, a learner started afresh."""

from l2e.common.mcaplog import read_messages
from l2e.common.messages import decode_weights
from l2e.common.signing import run_key
from l2e.common.transport import Keys, TransportConfig, open_session
from l2e.runs.actor_loop import run_actor
from l2e.runs.learner_loop import run_learner
from tests.conftest import Running, free_port, status_feed, stop_all, tiny_config, wait_for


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
                decode_weights(run_key("late", []).open(replies[0].ok.payload.to_bytes())).version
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


def test_an_impostor_without_the_secret_can_neither_serve_weights_nor_feed_rollouts(tmp_path):
    """A peer on the network that lacks the run's secret: its weights (version 10^9, all zeros,
    unsigned or signed with another key) are never loaded, its rollouts are rejected and counted."""
    import zenoh

    from l2e.common.messages import (
        Weights,
        WeightsAnnouncement,
        encode_announcement,
        encode_weights,
    )
    from l2e.common.signing import RunKey

    port = free_port()
    config = tiny_config("impostor", port, sac_env_steps=100_000)
    learner = Running(run_learner, config, tmp_path, False)
    actor = Running(run_actor, config, 0, tmp_path)
    keys, key, forger = (
        Keys("impostor"),
        run_key("impostor", [config.transport]),
        RunKey(b"x" * 32, True),
    )
    session = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    subscriber, statuses = status_feed(session, config)
    try:
        wait_for(
            lambda: statuses and statuses[-1]["weights_version"] >= 1,
            90,
            "the learner's first weights",
        )
        (reply,) = list(session.get(keys.weights, timeout=5.0))
        real = decode_weights(key.open(reply.ok.payload.to_bytes()))
        zeros = Weights(10**9, {name: value * 0 for name, value in real.state.items()})
        fakes = [encode_weights(zeros), forger.seal(encode_weights(zeros))]
        queryable = session.declare_queryable(
            keys.weights, lambda q: [q.reply(keys.weights, f) for f in fakes]
        )
        announcements = [encode_announcement(WeightsAnnouncement(10**9))]
        announcements.append(forger.seal(announcements[0]))
        rejected_before = statuses[-1]["rejected"]
        publisher = session.declare_publisher(
            keys.transitions(7), congestion_control=zenoh.CongestionControl.BLOCK
        )
        for _ in range(20):
            for payload in announcements:
                session.put(keys.announce, payload)
            publisher.put(forger.seal(b"a rollout that would steer training"))
        wait_for(
            lambda: statuses[-1]["rejected"] >= rejected_before + 20,
            60,
            "20 forged rollouts rejected",
        )
        wait_for(
            lambda: statuses[-1]["weights_version"] >= real.version + 2,
            60,
            "two more real versions",
        )
        queryable.undeclare()
    finally:
        subscriber.undeclare()
        session.close()
        stop_all([actor, learner])
    served = {r["version"]: r["digest"] for t, _, r in read_messages(tmp_path / "learner.mcap").messages
              if t == "/learner/weights"}  # fmt: skip
    held = [
        r for t, _, r in read_messages(tmp_path / "actor-0.mcap").messages if t == "/actor/weights"
    ]
    assert held and all(h["version"] < 10**9 and served[h["version"]] == h["digest"] for h in held)
    assert max(h["version"] for h in held) > real.version  # it kept following the real learner
