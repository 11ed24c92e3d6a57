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
        ({"listen": ("tcp/0.0.0.0:7447",)}, "beyond loopback without authentication"),
        (
            {"listen": ("tcp/10.1.2.3:7447",), "tls_root_ca": "ca.pem"},
            "beyond loopback",
        ),  # no client certificates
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


def test_loopback_endpoints_are_told_apart():
    from l2e.common.transport import is_loopback

    assert (
        is_loopback("tcp/127.0.0.1:7447")
        and is_loopback("udp/localhost:1")
        and is_loopback("tls/[::1]:7447")
    )
    assert not is_loopback("tcp/0.0.0.0:7447") and not is_loopback("tcp/10.0.0.1:7447")
    assert TransportConfig(listen=("tcp/0.0.0.0:7447",), insecure=True).listen  # said out loud


def test_a_password_comes_from_a_file_or_the_environment(tmp_path, monkeypatch):
    monkeypatch.delenv("L2E_ZENOH_PASSWORD", raising=False)
    with pytest.raises(ValueError, match="needs transport.password_file or L2E_ZENOH_PASSWORD"):
        TransportConfig(user="actor").password()
    (tmp_path / "pw").write_text("s3cret\n")
    assert TransportConfig(user="actor", password_file=str(tmp_path / "pw")).password() == "s3cret"
    monkeypatch.setenv("L2E_ZENOH_PASSWORD", "from-env")
    assert TransportConfig(user="actor").password() == "from-env"
    with pytest.raises(ValueError, match="no such file"):
        zenoh_config(TransportConfig(user="actor", password_file=str(tmp_path / "missing")))


def test_the_router_admits_the_right_password_and_refuses_a_wrong_one(tmp_path):
    """user/password through a dictionary file, as deploy/router.yaml sets it up, with real
    sessions: the right pair connects and its put arrives, a wrong one cannot connect at all."""
    port = free_port()
    (tmp_path / "users").write_text("actor:right-password\n")
    (tmp_path / "right").write_text("right-password\n")
    (tmp_path / "wrong").write_text("wrong-password\n")
    router = open_session(TransportConfig(mode="router", listen=(f"tcp/127.0.0.1:{port}",),
                                          dictionary_file=str(tmp_path / "users")))  # fmt: skip
    inbox = router.declare_subscriber("l2e/test/**", zenoh.handlers.FifoChannel(8))
    client = lambda name: TransportConfig(mode="client", connect=(f"tcp/127.0.0.1:{port}",), user="actor",  # noqa: E731
                                          password_file=str(tmp_path / name))  # fmt: skip
    try:
        good = open_session(client("right"))
        try:
            wait_for(
                lambda: good.put("l2e/test/x", b"hello") or inbox.try_recv() is not None,
                20,
                "the put",
            )
        finally:
            close_session(good)
        with pytest.raises(zenoh.ZError, match="Unable to connect"):
            close_session(open_session(client("wrong")))
    finally:
        close_session(router)
