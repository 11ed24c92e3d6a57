"""Start 1 learner + N actors from a deploy config, show live progress, restart crashed actors.

Ctrl-C or SIGTERM stops everything within seconds: children get SIGTERM (they finalize their
MCAP files and the learner checkpoints), then SIGKILL after a grace period. The summary says why
the run ended: the schedule finished, a failure, or a stop before the end (`stopped`), so that a
caller does not take a cut run for a trained one.
"""

from __future__ import annotations

import json
import os
import secrets
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import yaml

from l2e.common.config import private_dir, to_dict, write_private
from l2e.common.signing import SECRET_ENV
from l2e.common.terminal import human
from l2e.runs.run_config import RunConfig, load_run_config, pins_no_port, with_free_port
from l2e.sim.home_source import check_home_spec

GRACE_S = 8.0


def resolve_launch_config(
    path: str | None, run_id: str | None, sets: tuple[str, ...] = ()
) -> tuple[RunConfig, str]:
    config = load_run_config(path, sets)
    if pins_no_port(config):
        config = with_free_port(config)
    for home in config.schedule.train_homes:
        check_home_spec(home)  # before any process starts: a bad name is the user's, not a crash
    run_id = run_id or f"{config.run_name}-{time.strftime('%Y%m%d-%H%M%S')}"
    return replace(config, run_name=run_id), run_id


def trained_sac_env_steps(run_dir: Path) -> int | None:
    """The SAC env steps a run's checkpoint records; None where it has none, or one that does not
    load (the learner's own resume then fails on it, and the launcher reports that)."""
    from l2e.runs.learner_loop import CHECKPOINT

    path = Path(run_dir) / CHECKPOINT
    if not path.is_file():
        return None
    import pickle

    import torch

    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
        return int(state.get("extra", {}).get("counters", {}).get("sac_env_steps", 0))
    except (pickle.UnpicklingError, RuntimeError, EOFError, AttributeError, TypeError, ValueError):
        return None


def check_resumable(run_dir: Path, sac_env_steps: int) -> None:
    """A resume whose schedule ends before the run's checkpoint would train nothing and exit 0 as
    if it had (`make extend` with the 9,600-step configs' DECISIONS on a 96,000-step run): refuse
    it before any process starts or the run's config.yaml is rewritten."""
    done = trained_sac_env_steps(run_dir)
    if done is not None and sac_env_steps < done:
        raise ValueError(
            f"schedule.sac_env_steps {sac_env_steps} is below the {done} SAC env steps "
            f"{run_dir} has trained: resuming would train nothing (set it above {done})"
        )


@dataclass
class Child:
    role: str
    command: list[str]
    process: subprocess.Popen | None = None
    restarts: int = 0
    next_start: float = 0.0
    exits: list[int] = field(default_factory=list)

    def start(self, log_dir: Path) -> None:
        log = log_dir / f"{self.role}.log"
        with os.fdopen(os.open(log, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o600), "ab") as out:
            self.process = subprocess.Popen(self.command, stdout=out, stderr=subprocess.STDOUT)
        pids_path = log_dir / "processes.json"  # for users and tests: who runs where
        pids = json.loads(pids_path.read_text()) if pids_path.is_file() else {}
        pids[self.role] = self.process.pid
        write_private(pids_path, json.dumps(pids))


def launch(config_path: str | None, runs: str = "runs", run_id: str | None = None, resume: bool = False,
           progress: bool = True, max_seconds: float | None = None, stop: threading.Event | None = None,
           sets: tuple[str, ...] = ()) -> dict:  # fmt: skip
    config, run_id = resolve_launch_config(config_path, run_id, sets)
    run_dir = Path(runs) / run_id
    if resume:
        check_resumable(run_dir, config.schedule.sac_env_steps)
    private_dir(run_dir)
    resolved = run_dir / "config.yaml"
    write_private(resolved, yaml.safe_dump(to_dict(config), sort_keys=False))
    if not (
        os.environ.get(SECRET_ENV)
        or config.transport.secret_file
        or config.actor_transport.secret_file
    ):
        # a fresh secret for this run's processes, passed down in their environment, never on disk
        os.environ[SECRET_ENV] = secrets.token_hex(32)
    stop = stop or threading.Event()
    signalled = _stop_on_signals(stop)
    base = [sys.executable, "-m", "l2e.cli"]
    common = [str(resolved), "--run-dir", str(run_dir)]
    learner = Child("learner", [*base, "learner", *common, *(["--resume"] if resume else [])])
    actors = [Child(f"actor-{k}", [*base, "actor", *common, "--id", str(k)])
              for k in range(config.actors.count)]  # fmt: skip
    status: dict = {}
    session, subscriber = _status_listener(config, status)
    started = time.monotonic()
    summary = {"run_dir": str(run_dir), "restarts": {}}
    try:  # from the first child on: whatever fails, none is left behind
        learner.start(run_dir)
        for actor in actors:
            actor.start(run_dir)
        with _progress(progress, RunProgress.of(config)) as show:
            while not stop.is_set():
                outcome = _supervise_all(learner, actors, config.actors.max_restarts, run_dir)
                if outcome:
                    summary |= outcome
                    break
                show(status, actors, time.monotonic() - started)
                if max_seconds is not None and time.monotonic() - started > max_seconds:
                    summary["stopped"] = f"after --max-seconds {max_seconds:g}"
                    break
                time.sleep(0.2)
            else:
                summary["stopped"] = (
                    f"by {signal.Signals(signalled[0]).name}" if signalled else "by a stop request"
                )
                summary["signal"] = signalled[0] if signalled else None
    finally:
        _stop_all([learner, *actors])
        subscriber.undeclare()
        session.close()
    summary["restarts"] = {c.role: c.restarts for c in (learner, *actors)}
    summary["status"] = status
    write_private(run_dir / "launch_summary.json", json.dumps(summary, indent=2))
    return summary


def _stop_on_signals(stop: threading.Event) -> list[int]:
    """SIGTERM and SIGINT set `stop` (from the main thread only, where Python takes signals); the
    list returned collects the signals that came, so the summary can name the stop."""
    signalled: list[int] = []
    if threading.current_thread() is threading.main_thread():

        def on_signal(signum, _frame) -> None:
            signalled.append(signum)
            stop.set()

        signal.signal(signal.SIGTERM, on_signal)
        signal.signal(signal.SIGINT, on_signal)
    return signalled


def _supervise_all(learner: Child, actors: list[Child], max_restarts: int, run_dir: Path) -> dict:
    """One look at every child: {} while the run goes on, {"learner_exit": 0} when the learner
    finished its schedule, {"failed": why} when the learner or every actor failed for good."""
    code = learner.process.poll() if learner.process else None
    if code == 0:  # the schedule is done
        return {"learner_exit": 0}
    if code is not None and "--resume" not in learner.command:
        learner.command.append("--resume")  # a crashed learner continues its checkpoint
    _supervise(learner, max_restarts, run_dir)
    if learner.next_start == float("inf"):
        return {
            "failed": f"the learner exited with {learner.exits} and used its {max_restarts} restarts"
        }
    for actor in actors:
        _supervise(actor, max_restarts, run_dir)
    if actors and all(a.next_start == float("inf") for a in actors):
        return {"failed": f"every actor used its {max_restarts} restarts"}
    return {}


def _supervise(actor: Child, max_restarts: int, run_dir: Path) -> None:
    """Restart a crashed child with a doubling back-off, up to `max_restarts` times (then its
    next start is never: `next_start` is inf)."""
    code = actor.process.poll() if actor.process else None
    if actor.process is not None and code is not None:
        actor.exits.append(code)
        actor.process = None
        if actor.restarts < max_restarts:
            actor.next_start = time.monotonic() + min(2.0**actor.restarts, 30.0)
        else:
            actor.next_start = float("inf")
    if actor.process is None and time.monotonic() >= actor.next_start:
        actor.restarts += 1
        actor.start(run_dir)


def _stop_all(children: list[Child]) -> None:
    running = [c for c in children if c.process is not None and c.process.poll() is None]
    for child in running:
        child.process.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + GRACE_S
    for child in running:
        try:
            child.process.wait(timeout=max(deadline - time.monotonic(), 0.1))
        except subprocess.TimeoutExpired:
            child.process.kill()
            child.process.wait(timeout=5)


def _status_listener(config: RunConfig, status: dict):

    from l2e.common.messages import MessageError, decode_body
    from l2e.common.signing import run_key
    from l2e.common.transport import Keys, open_session

    key = run_key(config.run_name, [config.transport, config.actor_transport])
    session = open_session(replace(config.actor_transport, listen=()))

    def on_status(sample) -> None:
        try:
            update = decode_body(key.open(sample.payload.to_bytes()), "status")
            status.clear()
            status.update(update)
        except MessageError:
            pass

    return session, session.declare_subscriber(Keys(config.run_name).status, on_status)


@dataclass
class RunProgress:
    """Where a run stands against its targets: the demonstration episodes, the BC updates, then
    the SAC env steps; with the rate since the stage began, its percent and an ETA."""

    demo_episodes: int
    bc_updates: int
    sac_env_steps: int
    _stage: str = ""
    _since: tuple[float, float] = (0.0, 0.0)
    """(time, done) when the current stage was first seen: the ETA's rate is measured from there"""

    @classmethod
    def of(cls, config: RunConfig) -> RunProgress:
        bc = config.learner.bc
        pretrain = config.learner.pretrain
        return cls(
            bc.demo_episodes if pretrain else 0,
            bc.updates if pretrain else 0,
            config.schedule.sac_env_steps,
        )

    def stage(self, status: dict) -> tuple[str, int, int]:
        """(what, done, target) of the stage the status is in."""
        if status.get("phase") == "bc":
            if status.get("demo_episodes", 0) < self.demo_episodes:
                return "demonstration episodes", status.get("demo_episodes", 0), self.demo_episodes
            return "BC updates", status.get("bc_updates", 0), self.bc_updates
        return "SAC env steps", status.get("sac_env_steps", 0), self.sac_env_steps

    def line(self, status: dict, now_s: float) -> str:
        if not status:
            return "waiting for the learner's first status"
        what, done, target = self.stage(status)
        if what != self._stage:
            self._stage, self._since = what, (now_s, done)
        percent = 100.0 * done / max(target, 1)
        elapsed, progressed = now_s - self._since[0], done - self._since[1]
        if done >= target:
            eta = "done"
        elif progressed > 0 and elapsed > 0:
            eta = f"ETA {_duration((target - done) * elapsed / progressed)}"
        else:
            eta = "ETA -"
        return f"{what} {done}/{target} ({percent:.0f} %), {eta}"


def _duration(seconds: float) -> str:
    seconds = int(round(seconds))
    hours, rest = divmod(seconds, 3600)
    return f"{hours} h {rest // 60:02d} min" if hours else f"{rest // 60} min {rest % 60:02d} s"


class _progress:
    """A rich Live table of the learner's status and the actors' processes."""

    def __init__(self, enabled: bool, targets: RunProgress) -> None:
        self.enabled = enabled
        self.targets = targets
        self.live = None

    def __enter__(self):
        if self.enabled:
            from rich.live import Live

            self.live = Live(refresh_per_second=2, transient=False)
            self.live.__enter__()
        return self.show

    def show(self, status: dict, actors: list[Child], elapsed_s: float) -> None:
        if self.live is None:
            return
        from rich.table import Table

        table = Table(
            title=f"l2e launch: {self.targets.line(status, elapsed_s)}, {_duration(elapsed_s)} in"
        )
        table.add_column("figure")
        table.add_column("value")
        for key in ("phase", "transitions_per_s", "updates_per_s", "sac_env_steps", "sac_updates", "replay",
                    "weights_version", "alive_actors", "rejected", "recent_explored_m2"):  # fmt: skip
            table.add_row(key, human(status.get(key), 3))
        for actor in actors:
            version = status.get("actor_versions", {}).get(actor.role.split("-")[1], "-")
            state = "running" if actor.process and actor.process.poll() is None else "restarting"
            table.add_row(actor.role, f"{state}, weights v{version}, restarts {actor.restarts}")
        self.live.update(table)

    def __exit__(self, *exc):
        if self.live is not None:
            self.live.__exit__(*exc)
        return False
