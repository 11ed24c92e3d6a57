"""`l2e launch` and `l2e learner` as real processes: crashes, restarts, resume, clean shutdown."""

import json
import os
import signal
import subprocess
import sys

import yaml

from l2e.common.config import apply_overrides, to_dict
from l2e.common.mcaplog import read_messages
from l2e.runs.actor_loop import run_actor
from l2e.runs.learner_loop import run_learner  # noqa: F401  (imported to fail early if broken)
from tests.conftest import Running, free_port, tiny_config, wait_for


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is gone for our purposes
    with open(f"/proc/{pid}/stat") as handle:
        return handle.read().split()[2] != "Z"


def _metrics(path):
    return [r for t, _, r in read_messages(path).messages if t == "/learner/metrics"]


def test_launch_restarts_a_killed_actor_and_stops_cleanly(tmp_path):
    config = tiny_config("launch", None, sac_env_steps=100_000)  # launch picks the port
    config_path = tmp_path / "config.yaml"
    config_path.write_text(yaml.safe_dump(to_dict(config)))
    runs = tmp_path / "runs"
    launcher = subprocess.Popen([sys.executable, "-m", "l2e.cli", "launch", str(config_path), "--runs", str(runs),
                                 "--run-id", "r", "--quiet"])  # fmt: skip
    run_dir = runs / "r"
    try:
        pids = lambda: json.loads((run_dir / "processes.json").read_text())  # noqa: E731
        wait_for(
            lambda: (
                (run_dir / "learner.mcap").is_file()
                and any(m.get("sac_updates", 0) > 0 for m in _metrics(run_dir / "learner.mcap"))
            ),
            90,
            "SAC updates",
        )
        first = pids()["actor-0"]
        os.kill(first, signal.SIGKILL)
        wait_for(lambda: pids()["actor-0"] != first, 30, "the launcher to restart the actor")
        restarted = run_dir / "actor-0.r1.mcap"  # the new actor logs and steps before we stop
        wait_for(
            lambda: (
                restarted.is_file()
                and any(t == "/actor/step" for t, _, _ in read_messages(restarted).messages)
            ),
            90,
            "the restarted actor to step",
        )
        updates = max(m.get("sac_updates", 0) for m in _metrics(run_dir / "learner.mcap"))
        wait_for(lambda: max(m.get("sac_updates", 0) for m in _metrics(run_dir / "learner.mcap")) > updates + 5,
                 90, "training to go on after the crash")  # fmt: skip
    finally:
        children = list(pids().values()) if (run_dir / "processes.json").is_file() else []
        launcher.send_signal(signal.SIGINT)  # Ctrl-C: the same clean stop as SIGTERM
        try:
            launcher.wait(timeout=15)  # children get SIGTERM, then SIGKILL after 8 s
        finally:
            if launcher.poll() is None:  # never leave a launcher (and its children) running
                launcher.kill()
                for pid in children:
                    if _alive(pid):
                        os.kill(pid, signal.SIGKILL)
    # stopped before its schedule ended: not 0, so that `launch && pick-epoch` stops there
    assert not any(_alive(pid) for pid in children) and launcher.returncode == 128 + signal.SIGINT
    for name in ("learner.mcap", "actor-0.r1.mcap"):
        assert read_messages(run_dir / name).complete  # finalized on shutdown
    killed = read_messages(run_dir / "actor-0.mcap")  # the killed actor's log is kept and readable
    assert not killed.complete and any(t == "/actor/step" for t, _, _ in killed.messages)
    summary = json.loads((run_dir / "launch_summary.json").read_text())
    assert summary["restarts"]["actor-0"] >= 1
    # the run's folder and files are its owner's alone; the run secret is in no file of it
    import stat

    assert stat.S_IMODE(run_dir.stat().st_mode) == 0o700
    for path in run_dir.glob("*"):
        if path.is_file():
            assert stat.S_IMODE(path.stat().st_mode) == 0o600, path.name
    secret = os.environ.get("L2E_RUN_SECRET")  # the launcher's own, unless this test set none
    if secret:
        assert not any(secret.encode() in p.read_bytes() for p in run_dir.glob("*") if p.is_file())


def test_killed_learner_resumes_from_its_checkpoint(tmp_path):
    port = free_port()
    config = tiny_config("resume", port, sac_env_steps=100_000)
    config_path = tmp_path / "config.yaml"
    config_path.write_text(yaml.safe_dump(to_dict(config)))
    run_dir = tmp_path / "run"
    actor = Running(run_actor, config, 0, tmp_path / "actor")
    learner = subprocess.Popen(
        [sys.executable, "-m", "l2e.cli", "learner", str(config_path), "--run-dir", str(run_dir)]
    )
    try:
        import torch

        def checkpointed_updates():
            path = run_dir / "checkpoint.pt"
            try:
                return torch.load(path, weights_only=True)["sac_updates"] if path.is_file() else 0
            except Exception:
                return 0

        wait_for(lambda: checkpointed_updates() >= 10, 90, "a checkpoint with SAC updates")
        saved = checkpointed_updates()
        learner.send_signal(signal.SIGKILL)
        learner.wait(timeout=10)
        killed = read_messages(run_dir / "learner.mcap")
        assert not killed.complete and killed.messages  # readable after kill -9
        resumed = subprocess.Popen([sys.executable, "-m", "l2e.cli", "learner", str(config_path), "--run-dir",
                                    str(run_dir), "--resume"])  # fmt: skip
        try:
            new_log = run_dir / "learner.r1.mcap"  # the resumed learner appends a log of its own
            wait_for(
                lambda: (
                    new_log.is_file()
                    and any(m.get("sac_updates", 0) > saved for m in _metrics(new_log))
                ),
                90,
                "resumed updates",
            )
            first = _metrics(new_log)[0]
            assert first["sac_updates"] >= saved and first["phase"] == "sac"  # no BC again
            # the crashed learner's log is kept as it was
            assert len(read_messages(run_dir / "learner.mcap").messages) == len(killed.messages)
            # every version after the resume is above every version before it (resume 1: 2^32 up)
            before = max(r["version"] for t, _, r in killed.messages if t == "/learner/weights")
            wait_for(lambda: any(t == "/learner/weights" for t, _, _ in read_messages(new_log).messages), 60,
                     "the resumed learner's weights")  # fmt: skip
            after = [
                r["version"]
                for t, _, r in read_messages(new_log).messages
                if t == "/learner/weights"
            ]
            assert min(after) >= 1 << 32 > before
        finally:
            resumed.send_signal(signal.SIGTERM)
            resumed.wait(timeout=20)
        # a clean stop saves the replay: the next resume gets its transitions back
        assert (run_dir / "replay.npz").is_file()
        again = subprocess.Popen([sys.executable, "-m", "l2e.cli", "learner", str(config_path), "--run-dir",
                                  str(run_dir), "--resume"])  # fmt: skip
        try:
            third = run_dir / "learner.r2.mcap"

            def resumed_records():
                if not third.is_file():
                    return []
                return [r for t, _, r in read_messages(third).messages if t == "/learner/resumed"]

            wait_for(resumed_records, 60, "the second resume's record")
            (record,) = resumed_records()
            assert record["replay_restored"] > 0 and record["weights_version"] >= 2 << 32
        finally:
            again.send_signal(signal.SIGTERM)
            again.wait(timeout=20)
    finally:
        if learner.poll() is None:
            learner.kill()
        actor.join(30)


def test_launch_exits_non_zero_when_the_learner_fails_for_good(tmp_path, capsys):
    from l2e.cli import main

    config = apply_overrides(tiny_config("doomed", None), {"actors": {"max_restarts": 1}})
    config_path = tmp_path / "config.yaml"
    config_path.write_text(yaml.safe_dump(to_dict(config)))
    run_dir = tmp_path / "runs" / "r"
    run_dir.mkdir(parents=True)
    (run_dir / "checkpoint.pt").write_bytes(b"not a checkpoint")  # every --resume fails on it
    code = main(["launch", str(config_path), "--runs", str(tmp_path / "runs"), "--run-id", "r",
                 "--resume", "--quiet", "--max-seconds", "80"])  # fmt: skip
    assert code == 1
    err = capsys.readouterr().err
    assert "the learner exited with" in err and "used its 1 restarts" in err
    summary = json.loads((run_dir / "launch_summary.json").read_text())
    assert summary["restarts"]["learner"] == 1
    assert not any(
        _alive(pid) for pid in json.loads((run_dir / "processes.json").read_text()).values()
    )


def test_a_run_cut_by_max_seconds_exits_non_zero_and_says_how_to_go_on(tmp_path, capsys):
    from l2e.cli import main

    config = tiny_config("cut", None, sac_env_steps=100_000)
    config_path = tmp_path / "config.yaml"
    config_path.write_text(yaml.safe_dump(to_dict(config)))
    code = main(["launch", str(config_path), "--runs", str(tmp_path / "runs"), "--run-id", "r",
                 "--quiet", "--max-seconds", "2"])  # fmt: skip
    assert code == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("l2e launch: stopped after --max-seconds 2")
    assert "--run-id r --resume" in err[0]
    summary = json.loads((tmp_path / "runs" / "r" / "launch_summary.json").read_text())
    assert summary["stopped"] == "after --max-seconds 2" and "learner_exit" not in summary


def test_launch_refuses_a_bad_run_id_or_config_before_starting_anything(tmp_path, capsys):
    from l2e.cli import main

    for run_id in ("../../x", "/abs", "bad*id", ".hidden"):
        assert main(["launch", "--run-id", run_id, "--runs", str(tmp_path)]) == 2
    assert main(["launch", "--set", "actors.window=0", "--runs", str(tmp_path)]) == 2
    assert main(["launch", "--set", "schedule.epoch_env_steps=0", "--runs", str(tmp_path)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert (
        len(lines) == 6 and "run name '../../x'" in lines[0] and "actors.window must be" in lines[4]
    )
    assert list(tmp_path.iterdir()) == []  # no run folder, no process


def test_progress_names_the_stage_its_target_percent_and_eta():
    from l2e.runs.launch import RunProgress

    progress = RunProgress(demo_episodes=4, bc_updates=100, sac_env_steps=1000)
    assert progress.line({}, 0.0) == "waiting for the learner's first status"
    assert (
        progress.line({"phase": "bc", "demo_episodes": 1}, 0.0)
        == "demonstration episodes 1/4 (25 %), ETA -"
    )
    assert (
        progress.line({"phase": "bc", "demo_episodes": 2}, 60.0)
        == "demonstration episodes 2/4 (50 %), ETA 2 min 00 s"
    )
    assert progress.line({"phase": "bc", "demo_episodes": 4, "bc_updates": 0}, 61.0).startswith(
        "BC updates 0/100"
    )
    assert (
        progress.line({"phase": "sac", "sac_env_steps": 100}, 100.0)
        == "SAC env steps 100/1000 (10 %), ETA -"
    )
    # 200 steps in 40 s since the stage began: the 700 to go take 2 min 20 s
    assert (
        progress.line({"phase": "sac", "sac_env_steps": 300}, 140.0)
        == "SAC env steps 300/1000 (30 %), ETA 2 min 20 s"
    )
    assert progress.line({"phase": "sac", "sac_env_steps": 1000}, 150.0).endswith("(100 %), done")


def test_a_resume_whose_schedule_ends_before_the_checkpoint_is_refused_before_anything_starts(
    tmp_path,
):
    from l2e.learner.learner import Learner
    from l2e.runs.launch import check_resumable
    from l2e.runs.run_config import seeded_learner

    config = tiny_config("ahead", None)
    config_path = tmp_path / "config.yaml"
    config_path.write_text(yaml.safe_dump(to_dict(config)))
    run_dir = tmp_path / "runs" / "r"
    run_dir.mkdir(parents=True)
    learner = Learner(seeded_learner(config), 32, config.sim.viewpoints.max_viewpoints)
    learner.save(run_dir / "checkpoint.pt", {"counters": {"sac_env_steps": 500}})
    (run_dir / "config.yaml").write_text("as trained\n")

    def launch(steps: int):
        return subprocess.run([sys.executable, "-m", "l2e.cli", "launch", str(config_path), "--runs",
                               str(tmp_path / "runs"), "--run-id", "r", "--quiet", "--resume",
                               "--set", f"schedule.sac_env_steps={steps}", "--max-seconds", "0"],
                              capture_output=True, text=True, timeout=120)  # fmt: skip

    refused = launch(400)
    assert refused.returncode == 2
    assert refused.stderr.strip().splitlines() == [
        f"l2e launch: error: schedule.sac_env_steps 400 is below the 500 SAC env steps {run_dir}"
        " has trained: resuming would train nothing (set it above 500)"
    ]
    # nothing started: no process list, no log, and the run's record of its config kept
    assert not (run_dir / "processes.json").exists() and not (run_dir / "learner.mcap").exists()
    assert (run_dir / "config.yaml").read_text() == "as trained\n"
    check_resumable(run_dir, 500)  # its own schedule (a finished run resumed): not refused
    check_resumable(tmp_path / "fresh", 100)  # no checkpoint: a resume starts from scratch
    (run_dir / "checkpoint.pt").write_bytes(b"not a checkpoint")
    check_resumable(run_dir, 100)  # unreadable: the learner's resume fails on it, and says so
