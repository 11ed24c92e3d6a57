"""Names on the wire against rmw_zenoh's design document (docs/design.md of ros2/rmw_zenoh), whose
examples are quoted here verbatim, and type hashes against what a ROS 2 Jazzy install reports."""

import pytest
import xxhash

from l2e.ros.graph import (
    BEST_EFFORT,
    MAP_QOS,
    PUBLISHER,
    SUBSCRIPTION,
    TRANSIENT_LOCAL,
    NodeIdentity,
    QoS,
    dds_type_name,
    endpoint_token,
    fully_qualified,
    gid,
    node_token,
    parse_qos_keyexpr,
    qos_keyexpr,
    topic_keyexpr,
)
from l2e.ros.messages import Messages

STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"


def test_topic_keys_are_the_design_documents_examples():
    assert topic_keyexpr(0, "/chatter", "std_msgs/msg/String", STRING_HASH) == (
        "0/chatter/std_msgs::msg::dds_::String_/" + STRING_HASH
    )
    assert topic_keyexpr(0, "/robot1/chatter", "std_msgs/msg/String", STRING_HASH) == (
        "0/robot1/chatter/std_msgs::msg::dds_::String_/" + STRING_HASH
    )


def test_node_and_endpoint_tokens_are_the_design_documents_examples():
    listener = NodeIdentity("listener", domain_id=2)
    assert node_token(listener, "aac3178e146ba6f1fc6e6a4085e77f21", 0) == (
        "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/0/NN/%/%/listener"
    )
    assert endpoint_token(
        listener, "aac3178e146ba6f1fc6e6a4085e77f21", 0, 10, SUBSCRIPTION, "/chatter",
        "std_msgs/msg/String", STRING_HASH, QoS(depth=10),
    ) == (
        "@ros2_lv/2/aac3178e146ba6f1fc6e6a4085e77f21/0/10/MS/%/%/listener/%chatter/"
        f"std_msgs::msg::dds_::String_/{STRING_HASH}/::,10:,:,:,,"
    )  # fmt: skip
    talker = NodeIdentity("talker", domain_id=2)
    assert endpoint_token(
        talker, "8b20917502ee955ac4476e0266340d5c", 0, 10, PUBLISHER, "/chatter",
        "std_msgs/msg/String", STRING_HASH, QoS(depth=7),
    ).endswith("/0/10/MP/%/%/talker/%chatter/std_msgs::msg::dds_::String_/" + STRING_HASH + "/::,7:,:,:,,")  # fmt: skip


def test_a_namespaced_node_mangles_its_namespace_and_topics():
    node = NodeIdentity("explorer", namespace="/robot1")
    token = endpoint_token(node, "ab", 0, 3, PUBLISHER, fully_qualified("goal_pose", "/robot1"),
                           "geometry_msgs/msg/PoseStamped", "RIHS01_x", QoS())  # fmt: skip
    assert token.split("/")[6:10] == ["%", "%robot1", "explorer", "%robot1%goal_pose"]


def test_qos_strings_write_only_what_differs_from_rmw_zenohs_defaults():
    assert qos_keyexpr(QoS()) == "::,:,:,:,,"  # reliable, volatile, keep last 42
    assert qos_keyexpr(MAP_QOS) == ":1:,1:,:,:,,"
    assert qos_keyexpr(QoS(reliability=BEST_EFFORT, depth=5)) == "2::,5:,:,:,,"
    for qos in (
        QoS(),
        MAP_QOS,
        QoS(reliability=BEST_EFFORT, durability=TRANSIENT_LOCAL, history=2, depth=3),
    ):
        assert parse_qos_keyexpr(qos_keyexpr(qos)) == qos


@pytest.mark.parametrize(
    "text", ["", "::,10:,:,:", ":::::", "x::,1:,:,:,,", "::,10:1,2:,:,,", "::10:,:,:,,"]
)
def test_malformed_qos_strings_are_refused(text):
    with pytest.raises(ValueError):
        parse_qos_keyexpr(text)


def test_a_gid_is_the_xxh3_128_of_the_token_low_half_first():
    # XXH3-128("") is 99aa06d3014798d8 6001c324468d497f (high, low): rmw_zenoh memcpys the low
    # 64 bits first, each little-endian on the machines ROS runs on
    assert gid("").hex() == "7f498d4624c30160d8984701d306aa99"
    token = "@ros2_lv/0/ab/0/0/NN/%/%/n"
    assert gid(token) == xxhash.xxh3_128_intdigest(token.encode()).to_bytes(16, "little")
    assert gid(token) != gid(token + "x")


def test_type_names_and_hashes_are_those_a_jazzy_install_reports():
    messages = Messages("jazzy")
    # `ros2 topic info -v` on Jazzy, and rmw_zenoh's design document for String
    assert messages.type_hash("std_msgs/msg/String") == STRING_HASH
    assert messages.type_hash("nav_msgs/msg/OccupancyGrid") == (
        "RIHS01_8d348150c12913a31ee0ec170fbf25089e4745d17035792a1ba94d6f0bc0cfc7"
    )
    assert messages.type_hash("geometry_msgs/msg/PoseStamped") == (
        "RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8"
    )
    assert dds_type_name("nav_msgs/msg/OccupancyGrid") == "nav_msgs::msg::dds_::OccupancyGrid_"


@pytest.mark.parametrize("name", ["", "a//b", "/a/", "~/x", "1abc", "/a b", "/a/-b"])
def test_invalid_topic_names_are_refused(name):
    with pytest.raises(ValueError):
        fully_qualified(name)


@pytest.mark.parametrize(
    "kwargs",
    [dict(name="bad-name"), dict(name="n", namespace="rel"), dict(name="n", domain_id=233)],
)
def test_invalid_node_identities_are_refused(kwargs):
    with pytest.raises(ValueError):
        NodeIdentity(**kwargs)


def test_relative_names_resolve_in_the_namespace():
    assert fully_qualified("map") == "/map"
    assert fully_qualified("map", "/robot1") == "/robot1/map"
    assert fully_qualified("/map", "/robot1") == "/map"
