"""The learner's inbox: bounded in messages and bytes, oversized messages dropped on arrival."""

import threading

import pytest
import zenoh

from l2e.runs.edge_queue import EdgeQueue


class _Sample:
    def __init__(self, data: bytes) -> None:
        self.payload = zenoh.ZBytes(data)


def test_oversized_messages_are_dropped_and_counted():
    inbox = EdgeQueue(max_messages=4, max_bytes=1000, max_message_bytes=100)
    inbox(_Sample(b"x" * 101))
    inbox(_Sample(b"y" * 100))
    assert inbox.oversized == 1 and inbox.try_recv() == b"y" * 100 and inbox.try_recv() is None


def test_a_full_queue_holds_the_receive_thread_until_the_loop_takes_one():
    inbox = EdgeQueue(max_messages=10, max_bytes=250, max_message_bytes=100)
    for _ in range(2):
        inbox(_Sample(b"a" * 100))
    assert inbox.held_bytes == 200
    third = threading.Thread(target=inbox, args=(_Sample(b"b" * 100),))
    third.start()
    third.join(0.3)
    assert third.is_alive() and inbox.held_bytes == 200  # 300 would pass max_bytes: it waits
    assert inbox.try_recv() == b"a" * 100
    third.join(5)
    assert not third.is_alive() and inbox.held_bytes == 200
    inbox.close()  # a waiting thread is let go, nothing is kept
    blocked = threading.Thread(target=inbox, args=(_Sample(b"c" * 100),))
    blocked.start()
    blocked.join(5)
    assert not blocked.is_alive() and inbox.try_recv() is None


def test_a_message_limit_above_the_byte_bound_is_refused():
    with pytest.raises(ValueError, match="exceeds the queue's max_bytes"):
        EdgeQueue(4, 100, 1000)
