"""The run key: messages sealed with it open, anything else is rejected; where the secret comes from."""

import pytest

from l2e.common.messages import MessageError
from l2e.common.signing import SECRET_ENV, RunKey, run_key
from l2e.common.transport import TransportConfig


def test_sealed_messages_open_and_forged_or_altered_ones_do_not(monkeypatch):
    monkeypatch.setenv(SECRET_ENV, "a" * 32)
    key = run_key("r", [])
    sealed = key.seal(b"payload")
    assert key.open(sealed) == b"payload" and key.authentic
    with pytest.raises(MessageError, match="not signed with this run's secret"):
        RunKey(b"other" * 8, True).open(sealed)
    with pytest.raises(MessageError, match="not signed"):
        key.open(b"P" + sealed[1:])  # one byte changed
    with pytest.raises(MessageError, match="unsigned"):
        key.open(b"short")
    monkeypatch.setenv(SECRET_ENV, "b" * 32)
    with pytest.raises(MessageError):
        run_key("r", []).open(sealed)  # another run's secret


def test_the_secret_comes_from_the_environment_or_a_file_and_is_required_beyond_loopback(
    tmp_path, monkeypatch
):
    monkeypatch.delenv(SECRET_ENV, raising=False)
    loopback = TransportConfig(connect=("tcp/127.0.0.1:7447",))
    fallback = run_key("r", [loopback])
    assert not fallback.authentic and fallback == run_key("r", [loopback]) != run_key(
        "s", [loopback]
    )
    remote = TransportConfig(connect=("tcp/10.0.0.1:7447",))
    with pytest.raises(
        ValueError, match="beyond loopback: set L2E_RUN_SECRET or transport.secret_file"
    ):
        run_key("r", [remote])
    (tmp_path / "secret").write_text("c" * 40 + "\n")
    from_file = run_key(
        "r", [TransportConfig(connect=("tcp/10.0.0.1:7447",), secret_file=str(tmp_path / "secret"))]
    )
    monkeypatch.setenv(SECRET_ENV, "c" * 40)
    assert from_file.authentic and from_file == run_key("r", [remote])  # the same secret either way
    monkeypatch.setenv(SECRET_ENV, "short")
    with pytest.raises(ValueError, match="at least 16 characters"):
        run_key("r", [])
