"""pytest from a warm process, for `make mutation`: each mutant's test run forks a server that has
imported the third-party libraries already, instead of paying their import again.

    python tools/warm_pytest.py serve SOCKET     # in the tree the mutants are applied to
    python tools/warm_pytest.py run SOCKET -- PYTEST_ARGS...   # cosmic-ray's test command

Why: a mutant's tests take well under a second, but a fresh interpreter spends 6-9 s importing
torch, scipy, numba and the rest before the first test runs, which made `make mutation` hours per
module. The server imports only libraries outside this repository (never `l2e` or `tests`), so each
forked child imports the code under test from disk, mutant included, exactly as a fresh
interpreter would; it writes no bytecode, so a mutant is never read back from a stale .pyc. The
client exits with the child's pytest exit code. When the client goes (cosmic-ray's timeout kills
it), the server kills the child's process group, so a hung mutant does not keep running.
"""

from __future__ import annotations

import importlib
import json
import os
import selectors
import signal
import socket
import sys

# imported once in the server; the children inherit them (forking before any of them starts a
# thread: torch's pools start on the first operation, zenoh's runtime on the first session)
WARM_IMPORTS = (
    "numpy", "scipy.ndimage", "scipy.sparse.csgraph", "torch", "torch.nn", "numba", "pymunk",
    "gymnasium", "msgpack", "yaml", "mcap.writer", "mcap.reader", "foxglove_schemas_protobuf",
    "mcap_protobuf.writer", "PIL.Image", "matplotlib", "xxhash", "hypothesis", "pytest", "rosbags",
)  # fmt: skip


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
        with connection:
            request = json.loads(connection.makefile().readline())
            code = run_child(connection, request["args"])
            try:
                connection.sendall(f"{code}\n".encode())
            except OSError:
                pass  # the client is gone (timed out)


def run_child(connection: socket.socket, args: list[str]) -> int:
    pid = os.fork()
    if pid == 0:  # the child: a fresh pytest run in this warm interpreter
        os.setpgid(0, 0)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        import pytest

        try:
            code = int(pytest.main(args))
        except BaseException:
            code = 99
        os._exit(code)
    watch = selectors.DefaultSelector()
    watch.register(connection, selectors.EVENT_READ)
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(status) if os.WIFEXITED(status) else 98
        if watch.select(timeout=0.05) and not connection.recv(1, socket.MSG_PEEK):
            os.killpg(pid, signal.SIGKILL)  # the client hung up: cosmic-ray gave up on it
            os.waitpid(pid, 0)
            return 97


def run(path: str, args: list[str]) -> int:
    client = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    client.connect(path)
    client.sendall((json.dumps({"args": args}) + "\n").encode())
    reply = client.makefile().readline()
    return int(reply) if reply.strip() else 96


def main() -> int:
    if len(sys.argv) >= 3 and sys.argv[1] == "serve":
        return serve(sys.argv[2])
    if len(sys.argv) >= 4 and sys.argv[1] == "run" and sys.argv[3] == "--":
        return run(sys.argv[2], sys.argv[4:])
    print(__doc__.split("\n\n")[1], file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
