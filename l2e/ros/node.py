"""A ROS 2 node on a zenoh session, as rmw_zenoh makes one: graph tokens, publishers and
subscriptions whose samples carry the attachment, with the advanced publisher and subscriber
options rmw_zenoh picks per QoS (`rmw_publisher_data.cpp`, `rmw_subscription_data.cpp`).

    node = RosNode(session, NodeIdentity("l2e_explorer"), Messages("jazzy"))
    goals = node.publisher("/goal_pose", POSE_STAMPED, TOPIC_QOS)
    node.subscription("/map", OCCUPANCY_GRID, MAP_QOS, on_map)     # on_map(message, attachment)
    goals.publish(message)
    node.close()

A subscription's callback sees only samples that carry a valid attachment and decode as the
type; anything else is counted in `rejected` and dropped (it came from the network).
"""

from __future__ import annotations

import itertools
import logging
import threading
import time
from collections.abc import Callable

import zenoh
import zenoh.ext

from l2e.ros.attachment import Attachment
from l2e.ros.graph import (
    PUBLISHER,
    RELIABLE,
    SUBSCRIPTION,
    TRANSIENT_LOCAL,
    NodeIdentity,
    QoS,
    endpoint_token,
    fully_qualified,
    gid,
    node_token,
    topic_keyexpr,
)
from l2e.ros.messages import Messages

SAMPLE_MISS_HEARTBEAT_S = 0.5
"""rmw_zenoh's sporadic heartbeat of a reliable, transient-local publisher"""
log = logging.getLogger(__name__)


class _Endpoint:
    """A publisher's or subscription's names: the topic's key expression and the graph token."""

    def __init__(
        self, node: RosNode, topic: str, ros_type: str, qos: QoS, entity_id: int, kind: str
    ) -> None:
        self.topic, self.ros_type, self.qos = topic, ros_type, qos
        self._messages = node.messages
        type_hash = node.messages.type_hash(ros_type)
        self.keyexpr = topic_keyexpr(node.identity.domain_id, topic, ros_type, type_hash)
        self.token = endpoint_token(
            node.identity, node.zid, node.node_id, entity_id, kind, topic, ros_type, type_hash, qos
        )
        self.gid = gid(self.token)


class Publisher(_Endpoint):
    def __init__(self, node: RosNode, topic: str, ros_type: str, qos: QoS, entity_id: int) -> None:
        super().__init__(node, topic, ros_type, qos, entity_id, PUBLISHER)
        self._sequence = itertools.count(1)
        self._lock = threading.Lock()
        options = {}
        if qos.durability == TRANSIENT_LOCAL:
            options["publisher_detection"] = True
            options["cache"] = zenoh.ext.CacheConfig(max_samples=qos.depth)
            if qos.reliability == RELIABLE:
                options["sample_miss_detection"] = zenoh.ext.MissDetectionConfig(
                    sporadic_heartbeat=SAMPLE_MISS_HEARTBEAT_S
                )
        reliable = qos.reliability == RELIABLE
        self._publisher = zenoh.ext.declare_advanced_publisher(
            node.session, self.keyexpr,
            reliability=zenoh.Reliability.RELIABLE if reliable else zenoh.Reliability.BEST_EFFORT,
            congestion_control=zenoh.CongestionControl.BLOCK
            if reliable and qos.history == 2 else zenoh.CongestionControl.DROP,
            **options,
        )  # fmt: skip
        self._token = node.session.liveliness().declare_token(self.token)

    def publish(self, message) -> None:
        payload = self._messages.encode(message, self.ros_type)
        with self._lock:
            attachment = Attachment(next(self._sequence), time.time_ns(), self.gid)
            self._publisher.put(payload, attachment=attachment.encode())

    def close(self) -> None:
        self._token.undeclare()
        self._publisher.undeclare()


class Subscription(_Endpoint):
    def __init__(
        self,
        node: RosNode,
        topic: str,
        ros_type: str,
        qos: QoS,
        entity_id: int,
        callback: Callable[[object, Attachment], None],
    ) -> None:
        super().__init__(node, topic, ros_type, qos, entity_id, SUBSCRIPTION)
        self._callback = callback
        self.received = 0
        self.rejected = 0
        options = {}
        if qos.durability == TRANSIENT_LOCAL:
            options["subscriber_detection"] = True
            options["history"] = zenoh.ext.HistoryConfig(
                detect_late_publishers=True, max_samples=qos.depth
            )
            if qos.reliability == RELIABLE:
                options["recovery"] = zenoh.ext.RecoveryConfig(heartbeat=True)
        self._subscriber = zenoh.ext.declare_advanced_subscriber(
            node.session, self.keyexpr, self._on_sample, **options
        )
        self._token = node.session.liveliness().declare_token(self.token)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        try:
            if sample.attachment is None:
                raise ValueError("no attachment")
            attachment = Attachment.decode(sample.attachment.to_bytes())
            message = self._messages.decode(sample.payload.to_bytes(), self.ros_type)
        except ValueError as error:
            self.rejected += 1
            log.debug("%s: dropped a sample: %s", self.topic, error)
            return
        self.received += 1
        try:
            self._callback(message, attachment)
        except Exception:  # a callback's bug must not kill zenoh's receive thread silently
            log.exception("%s: the callback failed", self.topic)

    def close(self) -> None:
        self._token.undeclare()
        self._subscriber.undeclare()


class RosNode:
    """One node of a context (a zenoh session); entity ids count from the node's, as
    rmw_zenoh's context counter does."""

    def __init__(self, session: zenoh.Session, identity: NodeIdentity, messages: Messages) -> None:
        self.session, self.identity, self.messages = session, identity, messages
        self.zid = str(session.zid())
        self._ids = itertools.count()
        self.node_id = next(self._ids)
        self.token = node_token(identity, self.zid, self.node_id)
        self._token = session.liveliness().declare_token(self.token)
        self._entities: list[Publisher | Subscription] = []

    def publisher(self, topic: str, ros_type: str, qos: QoS) -> Publisher:
        entity = Publisher(self, self._resolve(topic), ros_type, qos, next(self._ids))
        self._entities.append(entity)
        return entity

    def subscription(
        self, topic: str, ros_type: str, qos: QoS, callback: Callable[[object, Attachment], None]
    ) -> Subscription:
        entity = Subscription(self, self._resolve(topic), ros_type, qos, next(self._ids), callback)
        self._entities.append(entity)
        return entity

    def _resolve(self, topic: str) -> str:
        return fully_qualified(topic, self.identity.namespace)

    def close(self) -> None:
        """Leave the graph (the tokens go, so `ros2 node list` stops showing the node)."""
        for entity in reversed(self._entities):
            entity.close()
        self._entities.clear()
        self._token.undeclare()
