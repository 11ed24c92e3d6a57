import os
import signal
import subprocess
import sys
import textwrap

from l2e.common.mcaplog import McapLog, read_messages
from tests.conftest import wait_for


def test_write_and_read_back(tmp_path):
    log = McapLog(tmp_path / "a.mcap")
    for i in range(50):
        log.write("/a", {"i": i})
        log.write("/b", {"j": -i}, schema_name="l2e.B")
    log.close()
    result = read_messages(tmp_path / "a.mcap")
    assert result.complete
    assert [r["i"] for t, _, r in result.messages if t == "/a"] == list(range(50))
    assert len([1 for t, _, _ in result.messages if t == "/b"]) == 50


def test_truncated_file_recovers_every_complete_chunk(tmp_path):
    log = McapLog(tmp_path / "a.mcap", flush_period_s=0.0)  # one chunk per message
    for i in range(100):
        log.write("/a", {"i": i})
    log.close()
    data = (tmp_path / "a.mcap").read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[: int(len(data) * 0.3)])
    result = read_messages(tmp_path / "cut.mcap")
    assert not result.complete
    values = [r["i"] for _, _, r in result.messages]
    assert values == list(range(len(values))) and 10 <= len(values) < 100


def test_kill_9_leaves_every_flushed_message_readable(tmp_path):
    path = tmp_path / "killed.mcap"
    script = textwrap.dedent(f"""
        import time
        from l2e.common.mcaplog import McapLog
        log = McapLog({str(path)!r})
        i = 0
        while True:
            log.write("/tick", {{"i": i, "t": time.time()}})
            i += 1
            time.sleep(0.01)
    """)
    process = subprocess.Popen([sys.executable, "-c", script])
    try:
        # the writer flushes about once a second: wait for two flushes' worth on disk
        wait_for(lambda: path.is_file() and len(read_messages(path).messages) >= 150, 60,
                 "flushed messages")  # fmt: skip
    finally:
        os.kill(process.pid, signal.SIGKILL)
        process.wait(timeout=10)
    result = read_messages(path)
    assert not result.complete
    ticks = [record["i"] for _, _, record in result.messages]
    assert len(ticks) >= 150 and ticks == list(range(len(ticks)))  # an intact prefix, in order


def test_a_damaged_chunk_is_skipped_and_reading_goes_on(tmp_path):
    path = tmp_path / "a.mcap"
    log = McapLog(path, flush_period_s=1e9)
    for i in range(3000):
        log.write("/a", {"i": i, "pad": "x" * 40})
        if i % 300 == 299:
            log.flush()  # one chunk per 300 messages
    log.close()
    data = bytearray(path.read_bytes())
    at = int(len(data) * 0.3)
    data[at : at + 64] = bytes(64)  # 64 zeroed bytes inside the file
    (tmp_path / "damaged.mcap").write_bytes(bytes(data))
    result = read_messages(tmp_path / "damaged.mcap")
    values = [r["i"] for _, _, r in result.messages]
    assert result.damaged_chunks >= 1
    assert 2400 <= len(values) < 3000 and values[-1] == 2999  # only the damaged part is lost
    assert values == sorted(values)
