"""Zenoh sessions on loopback: what a config turns into, a put that arrives, keys of a run."""

import json

import pytest
import zenoh

from l2e.common.transport import Keys, TransportConfig, close_session, open_session, zenoh_config
from tests.conftest import free_port, wait_for


def test_two_peers_on_loopback_exchange_a_message():
    port = free_port()
    listener = open_session(TransportConfig(listen=(f"tcp/127.0.0.1:{port}",)))
    talker = open_session(TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)))
    try:
        inbox = listener.declare_subscriber("l2e/test/**", zenoh.handlers.FifoChannel(8))
        received = []

        def arrived() -> bool:
            talker.put("l2e/test/hello", b"payload")
            sample = inbox.try_recv()
            if sample is not None:
                received.append(sample.payload.to_bytes())
            return bool(received)

        wait_for(arrived, 20, "the put to arrive")
        assert received[0] == b"payload"
    finally:
        close_session(talker)
        close_session(listener)


def test_the_config_reaches_zenoh():
    config = TransportConfig(
        listen=("tcp/127.0.0.1:7001",), connect=("tcp/127.0.0.1:7002",), lease_ms=5000
    )
    zconfig = zenoh_config(config)
    assert json.loads(zconfig.get_json("listen/endpoints")) == ["tcp/127.0.0.1:7001"]
    assert json.loads(zconfig.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7002"]
    assert json.loads(zconfig.get_json("scouting/multicast/enabled")) is False
    assert json.loads(zconfig.get_json("transport/link/tx/lease")) == 5000


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"mode": "mesh"}, "mode must be peer, client or router"),
        ({"user": "u"}, "user and password"),
    ],
)
def test_bad_transport_settings_are_named(fields, message):
    with pytest.raises(ValueError, match=message):
        TransportConfig(**fields)


def test_the_keys_of_a_run_live_under_its_name():
    keys = Keys("r1")
    assert keys.transitions(3) == "l2e/r1/transitions/3"
    assert zenoh.KeyExpr(keys.transitions_all).intersects(zenoh.KeyExpr(keys.transitions(3)))
    assert not zenoh.KeyExpr(keys.transitions_all).intersects(
        zenoh.KeyExpr(Keys("r2").transitions(3))
    )
    assert keys.alive_actor(0).startswith(keys.alive_actors[:-1])
