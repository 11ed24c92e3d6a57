"""A bench's journal: each finished episode on disk as it comes, so that a bench cut short (a
crash, a kill, the end of a sitting) goes on where it stopped when the same command runs again.

The large suite at six times its budgets plays for tens of minutes to hours, and `l2e bench`
writes its outputs only at the end; the journal (`episodes.partial.jsonl` in the output folder)
keeps what was played. Its first line is a digest of everything that decides the episodes: the
homes, planners and seeds, the sim config, and the size and time of every checkpoint file a
planner names. An earlier journal is used only when that digest matches; otherwise it is started
afresh. Episodes are deterministic for given settings (docs/exploration.md), so a resumed bench
gives the same episodes as one run straight through. The journal is removed once the outputs
are written.

    journal = BenchJournal(out_dir / JOURNAL_NAME, homes, planners, seeds, config)
    results = run_bench(homes, planners, seeds, config, journal=journal)
    write_outputs(results, out_dir)
    journal.remove()
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict
from pathlib import Path

from l2e.evaluation.episode import EpisodeResult

JOURNAL_NAME = "episodes.partial.jsonl"
TaskKey = tuple[str, str, int]
"""(home, planner, seed): one episode of a bench"""


def _named_files(planners: list[str]) -> dict[str, list[int]]:
    """[size, mtime_ns] of every existing file a planner spec names (l2e:PATH, A.pt+B.pt): a
    checkpoint trained again in place makes other episodes."""
    files = {}
    for spec in planners:
        for part in spec.replace("+", ":").split(":"):
            path = Path(part)
            if part and path.is_file():
                stat = path.stat()
                files[str(path.resolve())] = [stat.st_size, stat.st_mtime_ns]
    return files


def settings_digest(homes: list[str], planners: list[str], seeds: list[int], config) -> str:
    settings = {
        "homes": homes,
        "planners": planners,
        "seeds": list(seeds),
        "config": repr(config),
        "files": _named_files(planners),
    }
    return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()


class BenchJournal:
    def __init__(self, path: Path, homes: list[str], planners: list[str], seeds: list[int], config):
        self.path = Path(path)
        self.digest = settings_digest(homes, planners, seeds, config)
        self._handle = None

    def resume(self, tasks: list[TaskKey]) -> dict[TaskKey, EpisodeResult]:
        """The episodes of `tasks` that an earlier run of these settings finished; the journal
        is then open for more. A journal of other settings, or none, starts afresh."""
        done = self._read(set(tasks)) or {}
        # written again whole (a torn last line dropped), then appended to
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fresh = self.path.with_name(self.path.name + ".tmp")
        self._handle = fresh.open("w")
        self._write({"digest": self.digest})
        for task, episode in done.items():
            self.record(task, episode)
        self._handle.close()
        os.replace(fresh, self.path)
        self._handle = self.path.open("a")
        return done

    def _read(self, tasks: set[TaskKey]) -> dict[TaskKey, EpisodeResult] | None:
        if not self.path.is_file():
            return None
        done: dict[TaskKey, EpisodeResult] = {}
        with self.path.open() as handle:
            for number, line in enumerate(handle):
                try:
                    record = json.loads(line)
                    if number == 0:
                        if record.get("digest") != self.digest:
                            return None
                        continue
                    key = (record["task"][0], record["task"][1], int(record["task"][2]))
                    episode = EpisodeResult.from_dict(record["episode"])
                except (json.JSONDecodeError, KeyError, TypeError, IndexError, ValueError):
                    # a line cut by the crash that ended the last run: the episodes before it
                    # stand, anything after a torn line is not trusted
                    if number == 0:
                        return None
                    break
                if key in tasks:
                    done[key] = episode
        return done

    def record(self, task: TaskKey, episode: EpisodeResult) -> None:
        self._write({"task": list(task), "episode": asdict(episode)})

    def _write(self, record: dict) -> None:
        self._handle.write(json.dumps(record) + "\n")
        self._handle.flush()
        os.fsync(self._handle.fileno())

    def remove(self) -> None:
        """After the outputs are written: the journal's episodes are in them."""
        if self._handle is not None:
            self._handle.close()
            self._handle = None
        self.path.unlink(missing_ok=True)
