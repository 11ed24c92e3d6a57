"""Names on the wire: topic key expressions, liveliness tokens, QoS strings and GIDs.

rmw_zenoh (docs/design.md of ros2/rmw_zenoh, `liveliness_utils.cpp`) maps a topic to

    <domain_id>/<topic without leading or trailing slash>/<DDS type name>/<type hash>

and announces every node, publisher and subscription with a liveliness token

    @ros2_lv/<domain_id>/<zenoh id>/<node id>/<entity id>/<NN|MP|MS>/<enclave>/<namespace>/<node>
        [/<topic>/<type name>/<type hash>/<qos>]

(`/` mangled to `%`), which `ros2 node list` and `ros2 topic list` read. An entity's GID is the
XXH3-128 of its token, low half first; it travels in every message's attachment.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import xxhash

ADMIN_SPACE = "@ros2_lv"
NODE, PUBLISHER, SUBSCRIPTION = "NN", "MP", "MS"
RELIABLE, BEST_EFFORT = 1, 2
"""rmw_qos_reliability_policy_e"""
TRANSIENT_LOCAL, VOLATILE = 1, 2
"""rmw_qos_durability_policy_e"""
KEEP_LAST, KEEP_ALL = 1, 2
"""rmw_qos_history_policy_e"""
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class QoS:
    """The QoS a token announces. The defaults are rmw_zenoh's own (`qos.cpp`: reliable,
    volatile, keep last 42); `qos_keyexpr` writes only what differs from them, as rmw_zenoh
    does. Deadline, lifespan and liveliness stay at their defaults (infinite, automatic)."""

    reliability: int = RELIABLE
    durability: int = VOLATILE
    history: int = KEEP_LAST
    depth: int = 42

    def __post_init__(self) -> None:
        if self.reliability not in (RELIABLE, BEST_EFFORT):
            raise ValueError(
                f"QoS reliability must be 1 (reliable) or 2 (best effort), got {self.reliability}"
            )
        if self.durability not in (TRANSIENT_LOCAL, VOLATILE):
            raise ValueError(
                f"QoS durability must be 1 (transient local) or 2 (volatile), got {self.durability}"
            )
        if self.history not in (KEEP_LAST, KEEP_ALL) or self.depth < 1:
            raise ValueError(
                f"QoS history must be keep last (1) or all (2) with depth >= 1, got {self.history}, {self.depth}"
            )


DEFAULT_QOS = QoS()
MAP_QOS = QoS(durability=TRANSIENT_LOCAL, depth=1)
"""what map_server and slam_toolbox publish /map with, and what Nav2 subscribes with"""
TF_QOS = QoS(depth=100)
"""tf2's broadcaster and listener"""
TOPIC_QOS = QoS(depth=10)
"""rclcpp's default (`rclcpp::QoS(10)`)"""


def qos_keyexpr(qos: QoS) -> str:
    """rmw_zenoh's compact QoS string: `rel:dur:hist,depth:deadline:lifespan:liveliness`, each
    field empty where it equals the default (`::,10:,:,:,,` is keep last 10)."""
    default = DEFAULT_QOS

    def differs(value: int, base: int) -> str:
        return "" if value == base else str(value)

    return (
        f"{differs(qos.reliability, default.reliability)}:"
        f"{differs(qos.durability, default.durability)}:"
        f"{differs(qos.history, default.history)},{differs(qos.depth, default.depth)}:"
        ",:,:,,"
    )


def parse_qos_keyexpr(text: str) -> QoS:
    """The inverse of `qos_keyexpr` (graph tokens of other nodes); ValueError if malformed or if
    it sets a deadline, lifespan or liveliness this package does not model."""
    parts = text.split(":")
    if len(parts) != 6 or parts[3:] != [",", ",", ",,"] or parts[2].count(",") != 1:
        raise ValueError(f"not an rmw_zenoh QoS string: {text!r}")
    history, depth = parts[2].split(",")

    def field(value: str, default: int) -> int:
        if value == "":
            return default
        if not value.isdigit():
            raise ValueError(f"not an rmw_zenoh QoS string: {text!r}")
        return int(value)

    d = DEFAULT_QOS
    return QoS(
        field(parts[0], d.reliability), field(parts[1], d.durability),
        field(history, d.history), field(depth, d.depth),
    )  # fmt: skip


def dds_type_name(ros_type: str) -> str:
    """`nav_msgs/msg/OccupancyGrid` -> `nav_msgs::msg::dds_::OccupancyGrid_` (the name a CDR
    type has in DDS, and in rmw_zenoh's keys)."""
    package, kind, name = _split_type(ros_type)
    return f"{package}::{kind}::dds_::{name}_"


def _split_type(ros_type: str) -> tuple[str, str, str]:
    parts = ros_type.split("/")
    if len(parts) != 3 or parts[1] != "msg" or not all(_NAME.match(p) for p in parts):
        raise ValueError(f"not a ROS 2 message type (package/msg/Name): {ros_type!r}")
    return parts[0], parts[1], parts[2]


def fully_qualified(name: str, namespace: str = "/") -> str:
    """A topic name resolved against the node's namespace (`map` in `/robot1` -> `/robot1/map`);
    ValueError for what ROS 2 would reject."""
    if not name or "//" in name or name.endswith("/") and name != "/" or "~" in name:
        raise ValueError(f"not a valid ROS 2 topic name: {name!r}")
    full = name if name.startswith("/") else namespace.rstrip("/") + "/" + name
    if not all(_NAME.match(part) for part in full.strip("/").split("/")):
        raise ValueError(f"not a valid ROS 2 topic name: {name!r}")
    return full


def topic_keyexpr(domain_id: int, topic: str, ros_type: str, type_hash: str) -> str:
    """The key expression a topic's samples travel on."""
    return f"{domain_id}/{topic.strip('/')}/{dds_type_name(ros_type)}/{type_hash}"


def mangle(name: str) -> str:
    return name.replace("/", "%")


@dataclass(frozen=True)
class NodeIdentity:
    """Who a node is on the graph."""

    name: str
    namespace: str = "/"
    domain_id: int = 0
    enclave: str = "/"

    def __post_init__(self) -> None:
        if not _NAME.match(self.name):
            raise ValueError(f"not a valid ROS 2 node name: {self.name!r}")
        if not self.namespace.startswith("/"):
            raise ValueError(f"a ROS 2 namespace starts with '/', got {self.namespace!r}")
        if self.namespace != "/":
            fully_qualified("x", self.namespace)  # validates each part
        if not 0 <= self.domain_id <= 232:
            raise ValueError(f"ROS_DOMAIN_ID must be 0..232, got {self.domain_id}")


def node_token(node: NodeIdentity, zid: str, node_id: int) -> str:
    """The liveliness token of a node (its entity id is its node id)."""
    return "/".join(
        (ADMIN_SPACE, str(node.domain_id), zid, str(node_id), str(node_id), NODE,
         mangle(node.enclave), mangle(node.namespace), mangle(node.name))
    )  # fmt: skip


def endpoint_token(
    node: NodeIdentity,
    zid: str,
    node_id: int,
    entity_id: int,
    kind: str,
    topic: str,
    ros_type: str,
    type_hash: str,
    qos: QoS,
) -> str:
    """The liveliness token of a publisher (`MP`) or subscription (`MS`) of `topic` (fully
    qualified)."""
    if kind not in (PUBLISHER, SUBSCRIPTION):
        raise ValueError(f"entity kind must be {PUBLISHER} or {SUBSCRIPTION}, got {kind!r}")
    return "/".join(
        (ADMIN_SPACE, str(node.domain_id), zid, str(node_id), str(entity_id), kind,
         mangle(node.enclave), mangle(node.namespace), mangle(node.name), mangle(topic),
         dds_type_name(ros_type), type_hash, qos_keyexpr(qos))
    )  # fmt: skip


def gid(token: str) -> bytes:
    """An entity's 16-byte GID: XXH3-128 of its liveliness token, the low 64 bits first, each half
    little-endian (rmw_zenoh's `Entity` constructor)."""
    return xxhash.xxh3_128_intdigest(token.encode()).to_bytes(16, "little")
