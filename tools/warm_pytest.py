"""pytest from a warm process, for `make mutation`: each mutant's test run forks a server that has
imported the third-party libraries already, instead of paying their import again.

    python tools/warm_pytest.py serve SOCKET     # in the tree the mutants are applied to
    python tools/warm_pytest.py run SOCKET [--cpu-limit S] [--numba-cache DIR] -- PYTEST_ARGS...

Why: a mutant's tests take well under a second, but a fresh interpreter spends 6-9 s importing
torch, scipy, numba and the rest before the first test runs, which made `make mutation` hours per
module. The server imports only libraries outside this repository (never `l2e` or `tests`), so each
forked child imports the code under test from disk, mutant included, exactly as a fresh
interpreter would; it writes no bytecode, so a mutant is never read back from a stale .pyc. The
client prints the end of the child's output and exits with its pytest exit code.

With `--cpu-limit S` the child may use S seconds of CPU: a mutant that loops forever is stopped by
the CPU it burns, where a wall-clock limit also stops sound runs that a loaded machine slows down
(pytest-timeout's 120 s did, and counted them as kills). When the client goes (cosmic-ray's
timeout kills it), the server kills the child's process group, so a hung mutant does not keep
running.

With `--numba-cache DIR` the run's numba cache is a private copy of DIR, thrown away after. numba
checks a cached function against its own file only, not against the functions it calls from other
files: a caller compiled while a mutant of its callee was on disk keeps that mutant, and runs that
shared one cache crashed or failed later with no mutant applied. DIR holds what the unmutated tests
compiled, less the files that import the mutated module (tools/mutation.py).
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import resource
import selectors
import shutil
import signal
import socket
import sys
import tempfile

# imported once in the server; the children inherit them (forking before any of them starts a
# thread: torch's pools start on the first operation, zenoh's runtime on the first session)
WARM_IMPORTS = (
    "numpy", "scipy.ndimage", "scipy.sparse.csgraph", "torch", "torch.nn", "numba", "pymunk",
    "gymnasium", "msgpack", "yaml", "mcap.writer", "mcap.reader", "foxglove_schemas_protobuf",
    "mcap_protobuf.writer", "PIL.Image", "matplotlib", "xxhash", "hypothesis", "pytest", "rosbags",
)  # fmt: skip
OUTPUT_CHARS = 20_000
"""the end of a run's output that comes back to the client"""


def serve(path: str) -> int:
    sys.dont_write_bytecode = True
    sys.path[0] = os.getcwd()  # the tree under test first, as `python -m pytest` run there has it
    for name in WARM_IMPORTS:
        try:
            importlib.import_module(name)
        except ImportError:
            pass  # an optional extra not installed: the child imports it (or skips) as usual
    assert not any(m == "l2e" or m.startswith(("l2e.", "tests")) for m in sys.modules)
    if os.path.exists(path):
        os.unlink(path)
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(path)
    server.listen(1)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    while True:
        connection, _ = server.accept()
        with connection, tempfile.TemporaryFile() as output:
            request = json.loads(connection.makefile().readline())
            cache, private = request.get("numba_cache"), None
            if cache and not request.get("numba_cache_shared"):  # the run's own copy of it
                private = tempfile.mkdtemp(prefix="numba-")
                cache = shutil.copytree(cache, private, dirs_exist_ok=True)
            elif cache:
                os.makedirs(cache, exist_ok=True)
            try:
                reply = run_child(
                    connection, request["args"], request.get("cpu_limit_s"), output, cache
                )
            finally:
                if private:
                    shutil.rmtree(private, ignore_errors=True)
            try:
                connection.sendall((json.dumps(reply) + "\n").encode())
            except OSError:
                pass  # the client is gone (timed out)


def run_child(connection: socket.socket, args: list[str], cpu_limit_s, output, numba_cache) -> dict:
    """Fork, run pytest in the child under a CPU-time limit (RLIMIT_CPU: a mutant that loops
    forever is stopped by the CPU it burns, not by a wall clock that the machine's load
    stretches), and report its exit code, CPU seconds and the end of its output."""
    pid = os.fork()
    if pid == 0:  # the child: a fresh pytest run in this warm interpreter
        os.setpgid(0, 0)
        os.dup2(output.fileno(), 1)
        os.dup2(output.fileno(), 2)
        if cpu_limit_s:
            limit = int(math.ceil(cpu_limit_s))
            resource.setrlimit(resource.RLIMIT_CPU, (limit, limit + 5))
        if numba_cache:
            os.environ["NUMBA_CACHE_DIR"] = numba_cache
            import numba.core.config

            numba.core.config.reload_config()
        import pytest

        try:
            code = int(pytest.main(args))
        except BaseException:
            code = 99
        os._exit(code)
    watch = selectors.DefaultSelector()
    watch.register(connection, selectors.EVENT_READ)
    while True:
        done, status, usage = os.wait4(pid, os.WNOHANG)
        if done:
            break
        if watch.select(timeout=0.05) and not connection.recv(1, socket.MSG_PEEK):
            os.killpg(pid, signal.SIGKILL)  # the client hung up: cosmic-ray gave up on it
            os.waitpid(pid, 0)
            return {"code": 97, "cpu_s": None, "output": ""}
    output.seek(0)
    text = output.read()[-OUTPUT_CHARS:].decode(errors="replace")
    if os.WIFSIGNALED(status):
        if os.WTERMSIG(status) in (signal.SIGXCPU, signal.SIGKILL) and cpu_limit_s:
            text += f"\n{CPU_LIMIT_REACHED} ({cpu_limit_s:.0f} s)\n"
        code = 98
    else:
        code = os.waitstatus_to_exitcode(status)
    return {"code": code, "cpu_s": usage.ru_utime + usage.ru_stime, "output": text}


CPU_LIMIT_REACHED = "[warm_pytest] the run reached its CPU-time limit"


def request(
    path: str,
    args: list[str],
    cpu_limit_s: float | None = None,
    numba_cache: str | None = None,
    numba_cache_shared: bool = False,
) -> dict:
    """One run through the server: {"code", "cpu_s", "output"}. With `numba_cache` the run's
    numba cache starts as a copy of that folder and is thrown away after (shared: the folder itself,
    to fill it)."""
    client = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    client.connect(path)
    message = {"args": args, "cpu_limit_s": cpu_limit_s, "numba_cache": numba_cache,
               "numba_cache_shared": numba_cache_shared}  # fmt: skip
    client.sendall((json.dumps(message) + "\n").encode())
    reply = client.makefile().readline()
    return json.loads(reply) if reply.strip() else {"code": 96, "cpu_s": None, "output": ""}


def run(path: str, args: list[str], cpu_limit_s: float | None, numba_cache: str | None) -> int:
    answer = request(path, args, cpu_limit_s, numba_cache)
    sys.stdout.write(answer["output"])  # cosmic-ray keeps it with the mutant's result
    return int(answer["code"])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("serve").add_argument("socket")
    client = commands.add_parser("run")
    client.add_argument("socket")
    client.add_argument("--cpu-limit", type=float, help="CPU seconds the run may use")
    client.add_argument("--numba-cache", help="a numba cache folder the run starts from a copy of")
    argv = sys.argv[1:]
    split = argv.index("--") if "--" in argv else len(argv)  # pytest's arguments follow --
    args = parser.parse_args(argv[:split])
    if args.command == "serve":
        return serve(args.socket)
    return run(args.socket, argv[split + 1 :], args.cpu_limit, args.numba_cache)


if __name__ == "__main__":
    sys.exit(main())
