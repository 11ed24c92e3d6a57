"""Every message of a run carries an HMAC-SHA256 of its bytes under the run's secret.

A peer that can reach the zenoh network but does not hold the secret can neither serve weights to
the actors nor feed rollouts, credits or status to anyone: what it sends fails `open` and is
rejected and counted, like any malformed message. The secret comes from the environment
(L2E_RUN_SECRET, which `l2e launch` sets for its children with a fresh random value) or from
`transport.secret_file`; it is never written into a config or runs/.

Without either, a run whose endpoints are all on loopback uses a key derived from its name:
integrity against stray or garbled messages, not authenticity (any local process could compute
it, as it could read your files). A run with an endpoint beyond loopback refuses to start
without a secret.

    key = run_key(config.run_name, [config.transport, config.actor_transport])
    payload = key.seal(encode_rollout(rollout))
    rollout = decode_rollout(key.open(payload), ...)   # MessageError when forged or unsigned
"""

from __future__ import annotations

import hashlib
import hmac
import os
from dataclasses import dataclass
from pathlib import Path

from l2e.common.messages import MessageError
from l2e.common.transport import TransportConfig, is_loopback

SECRET_ENV = "L2E_RUN_SECRET"
MAC_BYTES = 32
MIN_SECRET_CHARS = 16


@dataclass(frozen=True)
class RunKey:
    secret: bytes
    authentic: bool
    """True for a secret from the environment or a file; False for the loopback fallback"""

    def seal(self, payload: bytes) -> bytes:
        return payload + hmac.new(self.secret, payload, hashlib.sha256).digest()

    def open(self, data: bytes) -> bytes:
        """The payload of a sealed message; MessageError unless its MAC checks out."""
        if len(data) < MAC_BYTES:
            raise MessageError("unsigned message: shorter than its signature")
        payload, mac = data[:-MAC_BYTES], data[-MAC_BYTES:]
        if not hmac.compare_digest(mac, hmac.new(self.secret, payload, hashlib.sha256).digest()):
            raise MessageError("message not signed with this run's secret")
        return payload


def run_key(run_name: str, transports: list[TransportConfig]) -> RunKey:
    """The run's key: L2E_RUN_SECRET, else the first `secret_file` of `transports`, else (all
    endpoints on loopback) one derived from the run's name."""
    secret = os.environ.get(SECRET_ENV)
    source = SECRET_ENV
    if not secret:
        files = [t.secret_file for t in transports if t.secret_file]
        if files:
            source = f"transport.secret_file {files[0]}"
            secret = Path(files[0]).read_text().strip() if Path(files[0]).is_file() else None
            if secret is None:
                raise ValueError(f"{source}: no such file")
    if secret:
        if len(secret) < MIN_SECRET_CHARS:
            raise ValueError(f"{source}: a run secret needs at least {MIN_SECRET_CHARS} characters")
        return RunKey(hashlib.sha256(secret.encode()).digest(), authentic=True)
    beyond = [e for t in transports for e in (*t.listen, *t.connect) if not is_loopback(e)]
    if beyond:
        raise ValueError(
            f"the run reaches {beyond[0]} beyond loopback: set {SECRET_ENV} or transport.secret_file "
            "(the same secret on every host) so that only this run's processes can send its messages"
        )
    return RunKey(hashlib.sha256(f"l2e loopback run {run_name}".encode()).digest(), authentic=False)
