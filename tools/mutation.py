"""`make mutation`: a mutation score for each core module, with cosmic-ray, against the module's own
unit tests (tests/ mirrors l2e/ file by file).

    python tools/mutation.py [l2e/explore/planners.py ...] [--out runs/mutation] [--timeout 120]

Every mutant is applied in a git worktree of HEAD under OUT/tree, never in this checkout. The
sessions are SQLite files (OUT/<module>.sqlite) that `cosmic-ray exec` resumes where it stopped,
so a run cut short by the end of a sitting goes on with the next `make mutation`; a module's session
starts again when the module, its test file, the helpers beside it or tests/conftest.py change. The operators are cosmic-ray's core set less those that only make noise
here: the bit, shift, power and modulo replacements of arithmetic operators, the random variable
inserters, and removing a decorator (dropping numba's `@njit` changes the speed, not the result).
Each mutant's tests run in a process forked from a warm server (tools/warm_pytest.py) that has the
third-party libraries imported, about 1-2 s a mutant instead of 8-10 s; the outcomes of all of
planners.py's and sac.py's mutants came out the same both ways.

It prints, per module, the mutants, how many the tests killed (a failing test, an error on import,
or a timeout) and how many survived, and writes OUT/report.json and OUT/survivors.txt (each
surviving mutant's line and operator, to kill with a test or argue equivalent in docs/testing.md).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import random
import shutil
import subprocess
import sys
import time
from pathlib import Path

import grimp
from scipy.stats import binomtest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import warm_pytest  # noqa: E402  (tools/ is not a package)

ROOT = Path(__file__).resolve().parents[1]
CORE = (
    "l2e/learner/sac.py", "l2e/learner/bc.py", "l2e/learner/replay.py", "l2e/common/messages.py",
    "l2e/actors/actor.py", "l2e/explore/planners.py", "l2e/explore/frontiers.py",
    "l2e/explore/viewpoints.py", "l2e/explore/navigation.py",
)  # fmt: skip
EXCLUDED_OPERATORS = (
    r"core/ReplaceBinaryOperator_.*_(Pow|RShift|LShift|BitOr|BitAnd|BitXor|Mod|FloorDiv)$",
    r"core/ReplaceBinaryOperator_(Pow|RShift|LShift|BitOr|BitAnd|BitXor|Mod)_.*",
    r"core/VariableInserter", r"core/VariableReplacer", r"core/RemoveDecorator",
)  # fmt: skip
BIN = Path(sys.executable).parent
SAMPLED_OUT = "sampled out"
WARM = ROOT / "tools" / "warm_pytest.py"
RUNNER = "warm pytest, CPU-time limit, no pytest-timeout, a private numba cache per run"
"""in every fingerprint: results of another way of running the tests are not reused"""
CPU_LIMIT_FACTOR = 10.0
MIN_CPU_LIMIT_S = 60.0
"""a mutant's tests may use 10x the CPU time of the module's tests without a mutant (at least
60 s); beyond that they loop, and the mutant counts as killed (by timeout)"""


def dotted(module: str) -> str:
    """l2e/explore/frontiers.py -> l2e.explore.frontiers"""
    return module.replace("/", ".").removesuffix(".py")


def tests_of(module: str) -> str:
    path = Path(module)
    return str(Path("tests") / path.parent.name / f"test_{path.name}")


def pytest_args(module: str) -> list[str]:
    """The module's own tests, stopping at the first failure; no per-test wall-clock timeout
    (pytest-timeout's 120 s failed sound runs on a loaded machine): the CPU limit stops loops."""
    return [
        "-x",
        "-q",
        "-p",
        "no:cacheprovider",
        "-p",
        "no:timeout",
        "--no-header",
        tests_of(module),
    ]


def config_text(
    module: str, timeout_s: float, socket_path: Path, cpu_limit_s: float, numba_cache: Path
) -> str:
    command = (
        f"{sys.executable} {WARM} run {socket_path} --cpu-limit {cpu_limit_s:.0f} "
        f"--numba-cache {numba_cache} -- " + " ".join(pytest_args(module))
    )
    excluded = ", ".join(json.dumps(p) for p in EXCLUDED_OPERATORS)
    return (
        "[cosmic-ray]\n"
        f'module-path = "{module}"\n'
        f"timeout = {timeout_s}\n"
        "excluded-modules = []\n"
        f"test-command = {json.dumps(command)}\n\n"
        '[cosmic-ray.distributor]\nname = "local"\n\n'
        f"[cosmic-ray.filters.operators-filter]\nexclude-operators = [{excluded}]\n"
    )


def head() -> str:
    return subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout.strip()  # fmt: skip


def worktree(out: Path) -> Path:
    """OUT/tree, checked out at HEAD (a mutant a cut-off run left behind is undone first)."""
    tree = out / "tree"
    commit = head()
    out.mkdir(parents=True, exist_ok=True)
    if tree.is_dir():
        subprocess.run(["git", "checkout", "-q", "--", "."], cwd=tree, check=True)
        subprocess.run(["git", "checkout", "-q", "--detach", commit], cwd=tree, check=True)
    else:
        subprocess.run(
            ["git", "worktree", "add", "-q", "--detach", str(tree), commit], cwd=ROOT, check=True
        )
    (out / "commit").write_text(commit)
    return tree


def sample_out(session: Path, keep: int, module: str) -> None:
    """Keep a seeded sample of `keep` of the session's pending mutants, the same sample on every
    machine (chosen by operator and occurrence, not cosmic-ray's random job ids); mark the rest
    skipped as "sampled out"."""
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    with use_db(str(session), WorkDB.Mode.open) as db:
        pending = sorted(
            db.pending_work_items,
            key=lambda item: [(m.operator_name, m.occurrence) for m in item.mutations],
        )
        chosen = {
            item.job_id for item in random.Random(module).sample(pending, min(keep, len(pending)))
        }
        for item in pending:
            if item.job_id not in chosen:
                db.set_result(
                    item.job_id,
                    WorkResult(output=SAMPLED_OUT, worker_outcome=WorkerOutcome.SKIPPED),
                )


def forget_importers(numba_cache: Path, module: str) -> None:
    """Drop from the unmutated tests' numba cache the module's own functions and those of every
    module that imports it, directly or not: their compiled code holds the module's code as it was
    (numba checks a cached function against its own file only), so a mutant must be compiled in."""
    name = dotted(module)
    graph = grimp.build_graph("l2e")
    stale = {name} | graph.find_downstream_modules(name)  # grimp's downstream: its importers
    # numba files a function's cache as <cache>/<folder>_<hash of the folder's path>/<file>.<fn>...
    patterns = {(dotted.split(".")[-2] + "_", dotted.split(".")[-1] + ".") for dotted in stale}
    for path in [p for p in numba_cache.rglob("*") if p.is_file()]:
        if any(path.parent.name.startswith(f) and path.name.startswith(b) for f, b in patterns):
            path.unlink()


def fingerprint(module: str, tree: Path, sample: int = 0) -> str:
    """What a session's results depend on: the module, its tests and the shared fixtures. A session
    whose fingerprint changed starts again; the others resume across commits."""
    digest = hashlib.sha256()
    helpers = sorted(
        str(p.relative_to(tree))
        for p in (tree / tests_of(module)).parent.glob("*.py")
        if not p.name.startswith("test_")
    )  # a test folder's shared references (tests/explore/reference_wfd.py)
    for path in (module, tests_of(module), "tests/conftest.py", *helpers):
        digest.update((tree / path).read_bytes())
    if sample:
        digest.update(f"sample {sample}".encode())
    digest.update(RUNNER.encode())
    return digest.hexdigest()


def run_module(module: str, out: Path, tree: Path, timeout_s: float, sample: int) -> dict:
    name = dotted(module)
    config, session = out / f"{name}.toml", out / f"{name}.sqlite"
    socket_path = out / "warm.sock"
    # init and the filters read the module and operators; the CPU limit is set after the baseline
    numba_cache = out / "numba" / name
    config.write_text(config_text(module, timeout_s, socket_path, MIN_CPU_LIMIT_S, numba_cache))
    stamp = out / f"{name}.fingerprint"
    wanted = fingerprint(module, tree, sample)
    whole = fingerprint(module, tree, 0)  # a session of every mutant serves any sample too
    held = stamp.read_text() if stamp.is_file() else None
    if held not in (wanted, whole) or not session.is_file():
        session.unlink(missing_ok=True)  # the module or its tests changed: its results do not hold
        stamp.write_text(wanted)
    if not session.is_file():
        subprocess.run([BIN / "cosmic-ray", "init", config, session], cwd=tree, check=True)
        subprocess.run([BIN / "cr-filter-operators", session, config], cwd=tree, check=True)
        subprocess.run([BIN / "cr-filter-pragma", session], cwd=tree, check=True)
        if sample:
            sample_out(session, sample, module)
    socket_path.unlink(missing_ok=True)
    server = subprocess.Popen([sys.executable, WARM, "serve", socket_path], cwd=tree)
    try:
        deadline = time.monotonic() + 120.0
        while not socket_path.exists():  # the server binds once its imports are done
            if server.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("mutation: the warm pytest server did not start")
            time.sleep(0.2)
        shutil.rmtree(numba_cache, ignore_errors=True)
        baseline = warm_pytest.request(
            str(socket_path), pytest_args(module), numba_cache=str(numba_cache),
            numba_cache_shared=True,
        )  # fmt: skip
        if baseline["code"] != 0:  # every mutant would count as killed
            sys.stdout.write(baseline["output"])
            raise RuntimeError(f"mutation: {tests_of(module)} fails without a mutant")
        forget_importers(numba_cache, module)
        cpu_limit_s = max(MIN_CPU_LIMIT_S, CPU_LIMIT_FACTOR * baseline["cpu_s"])
        config.write_text(config_text(module, timeout_s, socket_path, cpu_limit_s, numba_cache))
        subprocess.run([BIN / "cosmic-ray", "exec", config, session], cwd=tree, check=True)
    finally:
        server.terminate()
        server.wait(timeout=30)
        subprocess.run(["git", "checkout", "-q", "--", "."], cwd=tree, check=True)
    return summarize(module, session)


def summarize(module: str, session: Path) -> dict:
    dump = subprocess.run(
        [BIN / "cosmic-ray", "dump", session], capture_output=True, text=True, check=True
    )
    killed = survived = timeout = skipped = sampled_out = pending = 0
    survivors = []
    for line in dump.stdout.splitlines():
        item, result = json.loads(line)
        if result is None:
            pending += 1
            continue
        worker, test = result.get("worker_outcome"), result.get("test_outcome")
        if worker == "skipped" and result.get("output") == SAMPLED_OUT:
            sampled_out += 1
        elif worker == "skipped":
            skipped += 1
        elif (
            worker == "timeout"
            or result.get("output") == "timeout"
            or (warm_pytest.CPU_LIMIT_REACHED in (result.get("output") or ""))
        ):
            timeout += 1  # cosmic-ray's wall clock ("timeout") or the CPU limit: killed, but shown
        elif test in ("killed", "incompetent"):
            killed += 1
        elif test == "survived":
            survived += 1
            for mutation in item["mutations"]:
                survivors.append(f"{mutation['module_path']}:{mutation['start_pos'][0]} "
                                 f"{mutation['operator_name']} #{mutation['occurrence']}")  # fmt: skip
        else:
            killed += 1  # an abnormal end of the tests is a detection too
    done = killed + timeout + survived
    low, high = (
        binomtest(killed + timeout, done).proportion_ci(0.95) if done else (float("nan"),) * 2
    )
    return {
        "module": module, "mutants": done + pending, "done": done, "killed": killed,
        "timeout": timeout, "survived": survived, "skipped": skipped, "sampled_out": sampled_out,
        "score_percent": round(100.0 * (killed + timeout) / done, 1) if done else None,
        "score_ci95_percent": [round(100.0 * low, 1), round(100.0 * high, 1)]
        if done and sampled_out
        else None,  # a full run's score is exact
        "survivors": survivors,
    }  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("modules", nargs="*", default=list(CORE))
    parser.add_argument("--out", default=str(ROOT / "runs" / "mutation"))
    parser.add_argument(
        "--timeout", type=float, default=900.0,
        help="wall-clock s per mutant's test run, for tests that hang without using CPU (the CPU "
        "limit stops loops)",
    )  # fmt: skip
    parser.add_argument(
        "--sample", type=int, default=0, metavar="N",
        help="run a seeded sample of N mutants per module (0: all); the score's 95 %% interval "
        "(Clopper-Pearson) says what the sample tells of the whole",
    )  # fmt: skip
    parser.add_argument(
        "--report", action="store_true", help="only summarize the sessions there are"
    )
    args = parser.parse_args()
    out = Path(args.out).resolve()
    unknown = [
        m for m in args.modules if not (ROOT / m).is_file() or not (ROOT / tests_of(m)).is_file()
    ]
    if unknown:
        print(f"mutation: no module or no test file for {unknown[0]}", file=sys.stderr)
        return 2
    rows = []
    for module in args.modules:
        name = dotted(module)
        if args.report:
            if (out / f"{name}.sqlite").is_file():
                rows.append(summarize(module, out / f"{name}.sqlite"))
            continue
        # HEAD again before each module: tests committed while earlier modules ran are used
        rows.append(run_module(module, out, worktree(out), args.timeout, args.sample))
    print(f"{'module':32} {'mutants':>8} {'killed':>7} {'timeout':>8} {'survived':>9} {'score':>7}"
          f" {'95 % interval':>14}")  # fmt: skip
    for row in rows:
        score = "-" if row["score_percent"] is None else f"{row['score_percent']:.1f} %"
        if row["score_ci95_percent"] and row["sampled_out"]:
            score += f" {row['score_ci95_percent'][0]:>6.1f}-{row['score_ci95_percent'][1]:.1f} %"
        pending = (
            "" if row["done"] == row["mutants"] else f"  ({row['mutants'] - row['done']} to run)"
        )
        if row["sampled_out"]:
            pending += f"  (a sample: {row['sampled_out']} more not run)"
        print(f"{row['module']:32} {row['mutants']:>8} {row['killed']:>7} {row['timeout']:>8} "
              f"{row['survived']:>9} {score:>7}{pending}")  # fmt: skip
    (out / "report.json").write_text(json.dumps({"commit": (out / "commit").read_text() if (out / "commit").is_file() else None,
                                                 "modules": rows}, indent=2))  # fmt: skip
    (out / "survivors.txt").write_text(
        "\n".join(s for row in rows for s in row["survivors"]) + "\n"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
