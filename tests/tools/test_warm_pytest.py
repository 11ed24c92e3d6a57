"""tools/warm_pytest.py: every forked run reads the code under test from disk (a mutant is never
served from the warm parent or a stale .pyc), exit codes come back as pytest's, and a run whose
client is killed (cosmic-ray's timeout) does not keep going."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import wait_for

WARM = Path(__file__).resolve().parents[2] / "tools" / "warm_pytest.py"
TEST = """
import os, time
from target import VALUE

def test_value():
    if os.path.exists("hang"):
        open("pid", "w").write(str(os.getpid()))
        time.sleep(60)
    while os.path.exists("spin"):
        pass
    assert VALUE == 1
"""


@pytest.fixture
def server(tmp_path):
    (tmp_path / "target.py").write_text("VALUE = 1\n")
    (tmp_path / "test_target.py").write_text(TEST)
    sock = tmp_path / "warm.sock"
    process = subprocess.Popen([sys.executable, WARM, "serve", sock], cwd=tmp_path)
    wait_for(lambda: sock.exists() or process.poll() is not None, 60, "the server to bind")
    yield tmp_path, sock
    process.terminate()
    process.wait(timeout=30)


def run(sock, *options):
    command = [sys.executable, WARM, "run", sock, *options, "--", "-q", "-p", "no:cacheprovider"]
    return subprocess.Popen(command + ["test_target.py"], stdout=subprocess.PIPE, text=True)


def test_each_run_reads_the_module_from_disk(server):
    folder, sock = server
    assert run(sock).wait(timeout=60) == 0
    # the same size and, very likely, the same second: a .pyc keyed on (mtime, size) would be stale
    (folder / "target.py").write_text("VALUE = 2\n")
    assert run(sock).wait(timeout=60) == 1
    (folder / "target.py").write_text("VALUE = 1\n")
    assert run(sock).wait(timeout=60) == 0
    assert not (folder / "__pycache__").exists()


def test_a_killed_client_ends_its_run(server):
    folder, sock = server
    (folder / "hang").touch()
    pid_file = folder / "pid"
    client = run(sock)
    wait_for(lambda: pid_file.exists() and pid_file.read_text(), 60, "the test to start")
    child = int(pid_file.read_text())
    client.send_signal(signal.SIGKILL)
    client.wait(timeout=10)

    def gone():
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            return True
        return False

    wait_for(gone, 30, "the orphaned run to be killed")
    (folder / "hang").unlink()
    assert run(sock).wait(timeout=60) == 0  # and the server serves the next one


def test_a_run_that_spins_is_stopped_by_its_cpu_limit(server):
    folder, sock = server
    (folder / "spin").touch()
    client = run(sock, "--cpu-limit", "2")
    output, _ = client.communicate(timeout=90)
    assert client.returncode == 98 and "CPU-time limit (2 s)" in output
    (folder / "spin").unlink()
    client = run(sock, "--cpu-limit", "30")
    output, _ = client.communicate(timeout=60)
    assert client.returncode == 0 and "1 passed" in output  # the output comes back
