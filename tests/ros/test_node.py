"""RosNode on real zenoh sessions over loopback: samples carry rmw_zenoh's attachment and travel on
its keys, the graph sees the node's tokens (as `ros2 node list` reads them) until it closes, a
transient-local topic reaches a late subscriber, and bytes that are not the type are dropped."""

import pytest

from l2e.common.transport import TransportConfig, close_session, open_session
from l2e.ros.attachment import Attachment
from l2e.ros.graph import MAP_QOS, TOPIC_QOS, NodeIdentity
from l2e.ros.messages import STRING, Messages
from l2e.ros.node import RosNode
from tests.conftest import free_port, wait_for

messages = Messages("jazzy")


@pytest.fixture
def sessions():
    port = free_port()
    a = open_session(TransportConfig(listen=(f"tcp/127.0.0.1:{port}",)))
    b = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    yield a, b
    close_session(b)
    close_session(a)


def _tokens(session) -> set[str]:
    return {
        str(reply.ok.key_expr)
        for reply in session.liveliness().get("@ros2_lv/0/**", timeout=3)
        if reply.ok
    }


def test_messages_arrive_with_the_attachment_on_rmw_zenohs_key(sessions):
    a, b = sessions
    talker, listener = (
        RosNode(a, NodeIdentity("talker"), messages),
        RosNode(b, NodeIdentity("listener"), messages),
    )
    got, raw = [], []
    listener.subscription("chatter", STRING, TOPIC_QOS, lambda m, att: got.append((m.data, att)))
    key = "0/chatter/std_msgs::msg::dds_::String_/RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
    spy = b.declare_subscriber(key, lambda s: raw.append(s))
    publisher = talker.publisher("chatter", STRING, TOPIC_QOS)
    wait_for(lambda: _tokens(b) >= {publisher.token}, 10, "the publisher's token")
    publisher.publish(messages.string("hello"))
    publisher.publish(messages.string("again"))
    wait_for(lambda: len(got) == 2 and len(raw) == 2, 10, "two messages")
    assert [text for text, _ in got] == ["hello", "again"]
    assert [att.sequence_number for _, att in got] == [1, 2]
    assert all(att.source_gid == publisher.gid for _, att in got)
    assert got[0][1].source_timestamp_ns <= got[1][1].source_timestamp_ns
    assert Attachment.decode(raw[0].attachment.to_bytes()) == got[0][1]
    spy.undeclare()
    talker.close()
    listener.close()


def test_the_graph_sees_nodes_and_endpoints_until_they_close(sessions):
    a, b = sessions
    node = RosNode(a, NodeIdentity("l2e_explorer", namespace="/robot1"), messages)
    publisher = node.publisher("goal_pose", STRING, TOPIC_QOS)
    subscription = node.subscription("/map", STRING, MAP_QOS, lambda m, att: None)
    zid = str(a.zid())
    expected = {
        f"@ros2_lv/0/{zid}/0/0/NN/%/%robot1/l2e_explorer",
        publisher.token,
        subscription.token,
    }
    wait_for(lambda: _tokens(b) >= expected, 10, "the node's tokens")
    assert publisher.token.startswith(
        f"@ros2_lv/0/{zid}/0/1/MP/%/%robot1/l2e_explorer/%robot1%goal_pose/"
    )
    assert subscription.token.startswith(f"@ros2_lv/0/{zid}/0/2/MS/%/%robot1/l2e_explorer/%map/")
    assert subscription.token.endswith("/:1:,1:,:,:,,")
    node.close()
    wait_for(lambda: not (_tokens(b) & expected), 10, "the tokens to go")


def test_a_transient_local_topic_reaches_a_subscriber_that_comes_later(sessions):
    a, b = sessions
    talker, listener = (
        RosNode(a, NodeIdentity("map_server"), messages),
        RosNode(b, NodeIdentity("late"), messages),
    )
    talker.publisher("map", STRING, MAP_QOS).publish(messages.string("the map"))
    got = []
    listener.subscription("map", STRING, MAP_QOS, lambda m, att: got.append(m.data))
    wait_for(lambda: got == ["the map"], 10, "the cached map")
    talker.close()
    listener.close()


def test_samples_that_are_not_the_type_are_dropped_and_counted(sessions):
    a, b = sessions
    listener = RosNode(b, NodeIdentity("listener"), messages)
    got = []
    subscription = listener.subscription(
        "chatter", STRING, TOPIC_QOS, lambda m, att: got.append(m.data)
    )
    wait_for(lambda: subscription.token in _tokens(a), 10, "the subscription's token")
    good_attachment = Attachment(1, 0, bytes(16)).encode()
    good_payload = messages.encode(messages.string("ok"), STRING)
    for payload, attachment in [
        (good_payload, None),  # rmw_zenoh drops a sample without its attachment
        (good_payload, b"\x01\x02"),
        (b"\x00\x01\x00\x00\xff\xff\xff\x7f", good_attachment),  # a string of 2 GB
        (b"junk", good_attachment),
        (good_payload, good_attachment),
    ]:
        a.put(subscription.keyexpr, payload, attachment=attachment)
    wait_for(lambda: got == ["ok"] and subscription.rejected == 4, 10, "one message, four dropped")
    listener.close()


def test_a_callback_that_raises_does_not_stop_the_subscription(sessions):
    a, b = sessions
    talker, listener = (
        RosNode(a, NodeIdentity("talker"), messages),
        RosNode(b, NodeIdentity("listener"), messages),
    )
    seen = []

    def callback(message, attachment):
        seen.append(message.data)
        if len(seen) == 1:
            raise RuntimeError("a bug in the callback")

    subscription = listener.subscription("chatter", STRING, TOPIC_QOS, callback)
    publisher = talker.publisher("chatter", STRING, TOPIC_QOS)
    wait_for(lambda: subscription.token in _tokens(a), 10, "the subscription's token")
    publisher.publish(messages.string("one"))
    publisher.publish(messages.string("two"))
    wait_for(lambda: seen == ["one", "two"], 10, "both messages")
    talker.close()
    listener.close()
