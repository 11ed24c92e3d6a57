"""EdgeQueue: the learner's inbox of rollout messages, bounded in messages and in bytes.

zenoh's receive thread calls it with each sample. A message above `max_message_bytes` is dropped
there and counted (`oversized`): its bytes never wait in the queue. The rest wait until the loop
takes them, at most `max_messages` of them and `max_bytes` in all; when either bound is reached
the receive thread waits (the same back-pressure as zenoh's own FifoChannel), so the learner's
memory for unread messages is at most `max_bytes` whatever a peer sends. Real actors never get
there: `actors.count x actors.window` rollouts in flight fit the queue (RunConfig checks it).

    inbox = EdgeQueue(64, 256 << 20, 8 << 20)
    subscriber = session.declare_subscriber(key, inbox)
    payload = inbox.try_recv()          # bytes or None
    inbox.close()                       # before undeclaring: frees a waiting receive thread
"""

from __future__ import annotations

import threading
from collections import deque

WAIT_SLICE_S = 0.5
"""a waiting receive thread looks at `closed` this often"""


class EdgeQueue:
    def __init__(self, max_messages: int, max_bytes: int, max_message_bytes: int) -> None:
        if max_message_bytes > max_bytes:
            raise ValueError(
                f"max_message_bytes {max_message_bytes} exceeds the queue's max_bytes {max_bytes}"
            )
        self.max_messages, self.max_bytes, self.max_message_bytes = (
            max_messages,
            max_bytes,
            max_message_bytes,
        )
        self._items: deque[bytes] = deque()
        self._bytes = 0
        self._changed = threading.Condition()
        self.oversized = 0
        self.closed = False

    def __call__(self, sample) -> None:
        """zenoh's handler: size first (no copy), then wait for room, then keep the bytes."""
        size = len(sample.payload)
        if size > self.max_message_bytes:
            with self._changed:
                self.oversized += 1
            return
        with self._changed:
            while not self.closed and (
                len(self._items) >= self.max_messages or self._bytes + size > self.max_bytes
            ):
                self._changed.wait(WAIT_SLICE_S)
            if self.closed:
                return
            self._items.append(sample.payload.to_bytes())
            self._bytes += size

    def try_recv(self) -> bytes | None:
        with self._changed:
            if not self._items:
                return None
            payload = self._items.popleft()
            self._bytes -= len(payload)
            self._changed.notify_all()
            return payload

    @property
    def held_bytes(self) -> int:
        return self._bytes

    def close(self) -> None:
        with self._changed:
            self.closed = True
            self._items.clear()
            self._bytes = 0
            self._changed.notify_all()
