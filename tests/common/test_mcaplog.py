import json
import os
import signal
import subprocess
import sys
import textwrap

from mcap.reader import make_reader

from l2e.common.mcaplog import McapLog, read_messages
from l2e.common.scene_msgs import robot_pose_msg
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
    chunks, position = [], 8  # after the magic: walk the records (opcode, 8-byte length, content)
    while position + 9 <= len(data):
        length = int.from_bytes(data[position + 1 : position + 9], "little")
        if data[position] == 0x06:
            chunks.append((position, length))
        position += 9 + length
    assert len(chunks) == 10
    start, length = chunks[3]
    at = start + 9 + length // 2
    data[at : at + 64] = bytes(64)  # 64 zeroed bytes inside the fourth chunk
    (tmp_path / "damaged.mcap").write_bytes(bytes(data))
    result = read_messages(tmp_path / "damaged.mcap")
    values = [r["i"] for _, _, r in result.messages]
    assert result.damaged_chunks == 1 and result.complete
    assert values == [i for i in range(3000) if not 900 <= i < 1200]  # that chunk alone is lost
    header = bytearray(path.read_bytes())
    header[chunks[3][0] : chunks[3][0] + 9] = bytes(9)  # a zeroed record header: resynchronized
    (tmp_path / "header.mcap").write_bytes(bytes(header))
    resynced = [r["i"] for _, _, r in read_messages(tmp_path / "header.mcap").messages]
    assert resynced == [i for i in range(3000) if not 900 <= i < 1200]


def test_metric_names_are_written_nested_and_read_back_flat(tmp_path):
    log = McapLog(tmp_path / "m.mcap")
    log.write(
        "/m",
        {"phase": "sac", "losses/qf_loss": 0.5, "actor_versions": {"0": 3}, "gap": float("nan")},
    )
    log.close()
    reader = make_reader((tmp_path / "m.mcap").open("rb"))
    ((schema, channel, message),) = reader.iter_messages()
    on_disk = json.loads(message.data)
    assert on_disk["losses"] == {"qf_loss": 0.5}  # "/" is not a message path
    assert "gap" not in on_disk  # NaN: no value, a gap in a plot
    properties = json.loads(schema.data)["properties"]
    assert set(properties) == {"phase", "losses", "actor_versions"}
    assert properties["losses"]["properties"]["qf_loss"]["type"] == "number"
    assert properties["actor_versions"] == {
        "type": "object",
        "properties": {"0": {"type": "number"}},
    }
    ((_, _, record),) = read_messages(tmp_path / "m.mcap").messages
    assert record == {"phase": "sac", "losses/qf_loss": 0.5, "actor_versions": {"0": 3}}


def test_schema_template_lists_fields_the_first_record_lacks(tmp_path):
    log = McapLog(tmp_path / "t.mcap")
    log.write("/m", {"phase": "bc"}, schema_template={"phase": "bc", "losses/qf_loss": 0.0})
    log.close()
    ((schema, _, _),) = make_reader((tmp_path / "t.mcap").open("rb")).iter_messages()
    assert "qf_loss" in json.loads(schema.data)["properties"]["losses"]["properties"]


def test_protobuf_messages_and_one_monotone_clock(tmp_path):
    log = McapLog(tmp_path / "p.mcap")
    stamps = [log.now_ns() for _ in range(1000)]
    assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
    pose = robot_pose_msg(1.0, 2.0, 0.5, log.now_ns())
    log.write_proto("/robot/pose", pose)
    log.write("/a", {"i": 1})
    log.close()
    result = read_messages(tmp_path / "p.mcap")
    (topic, log_time, decoded), record = result.messages[0], result.messages[1][2]
    assert topic == "/robot/pose" and decoded.pose.position.y == 2.0 and record == {"i": 1}
    assert (
        log_time > decoded.timestamp.ToNanoseconds() > stamps[-1]
    )  # the stamp and log time share the clock
    only = read_messages(tmp_path / "p.mcap", topics={"/a"}).messages
    assert [t for t, _, _ in only] == ["/a"]
