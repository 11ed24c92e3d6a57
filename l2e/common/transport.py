"""Zenoh sessions and key expressions. Loopback only unless a config says otherwise.

Keys under `l2e/<run>/`: `transitions/<actor>` (Rollout), `weights` (queryable: the current
Weights), `weights/announce` (a new version exists), `credits` (rollouts the learner has taken,
per actor), `alive/<role>/<id>` (liveliness tokens), `status` (learner progress),
`errors/<actor>` (an actor's traceback before it dies).

Back-pressure is end to end: an actor keeps at most `window` rollouts in flight (sent, not yet
taken by the learner), so a slow learner slows the actors without ever stalling zenoh's link
(queries and announcements share it); puts use congestion control Block, so zenoh never drops.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import zenoh


@dataclass(frozen=True)
class TransportConfig:
    """How a process joins the zenoh network."""

    mode: str = "peer"
    """`peer` (no router needed) or `client` (through a router, `l2e router`)"""
    listen: tuple[str, ...] = ()
    """endpoints this process listens on, e.g. tcp/127.0.0.1:7447 (the learner in local.yaml)"""
    connect: tuple[str, ...] = ()
    """endpoints to connect to (the learner's or a router's); retried until they answer"""
    multicast_scouting: bool = False
    """off by default: discovery goes through the listed endpoints only"""
    tls_root_ca: str | None = None
    """for tls/ endpoints: the CA that signed the peers' certificates"""
    tls_certificate: str | None = None
    tls_private_key: str | None = None
    user: str | None = None
    """user/password authentication: the user this process presents when it connects"""
    password_file: str | None = None
    """a file holding that user's password (first line); without one, the environment variable
    L2E_ZENOH_PASSWORD. Never the password itself: configs are copied into runs/"""
    dictionary_file: str | None = None
    """for a process that others connect to (the learner listening, a router): `user:password`
    lines of the peers it accepts; any other peer is refused"""
    insecure: bool = False
    """allow listening beyond loopback without authentication (a network you trust entirely)"""
    secret_file: str | None = None
    """a file holding the run secret that signs every message (l2e/common/signing.py); without
    one, L2E_RUN_SECRET"""
    lease_ms: int = 30_000
    shared_memory: bool = True
    """zenoh's shared memory for payloads over 3 KB between processes on one host (its default).
    Processes in separate network namespaces of one machine still share it, so a bench that plays
    separate hosts that way turns it off to put the bytes on the links"""
    """a link silent this long is closed; above zenoh's 10 s because a learner busy with a long
    update burst may hold its receive thread (the Block back-pressure) for seconds"""

    def __post_init__(self) -> None:
        if self.mode not in ("peer", "client", "router"):
            raise ValueError(f"transport mode must be peer, client or router, got '{self.mode}'")
        if not 100 <= self.lease_ms <= 3_600_000:
            raise ValueError(f"transport.lease_ms must be in [100, 3600000], got {self.lease_ms}")
        public = [e for e in self.listen if not is_loopback(e)]
        if public and not self.authenticated and not self.insecure:
            raise ValueError(
                f"listens on {public[0]} beyond loopback without authentication: set "
                "transport.dictionary_file (the peers' user:password lines), or TLS with client "
                "certificates (tls_root_ca, tls_certificate, tls_private_key), or insecure: true"
            )

    @property
    def authenticated(self) -> bool:
        """Whether peers that connect here must prove who they are (a password or a certificate)."""
        mutual_tls = bool(self.tls_root_ca and self.tls_certificate and self.tls_private_key)
        return self.dictionary_file is not None or mutual_tls

    def password(self) -> str:
        """The password of `user`: from `password_file`, else L2E_ZENOH_PASSWORD."""
        if self.password_file is not None:
            lines = Path(self.password_file).read_text().splitlines()
            if lines and lines[0]:
                return lines[0]
            raise ValueError(f"transport.password_file {self.password_file} is empty")
        if os.environ.get(PASSWORD_ENV):
            return os.environ[PASSWORD_ENV]
        raise ValueError(
            f"transport.user {self.user!r} needs transport.password_file or {PASSWORD_ENV}"
        )


PASSWORD_ENV = "L2E_ZENOH_PASSWORD"
LOOPBACK_HOSTS = ("localhost", "[::1]", "::1")


def is_loopback(endpoint: str) -> bool:
    """tcp/127.0.0.1:7447, udp/localhost:7447, tls/[::1]:7447: only this machine can connect."""
    address = endpoint.split("/", 1)[-1].split("#", 1)[0]
    host = address.rsplit(":", 1)[0]
    return host.startswith("127.") or host in LOOPBACK_HOSTS


def zenoh_config(config: TransportConfig) -> zenoh.Config:
    for name in (
        "password_file",
        "dictionary_file",
        "tls_root_ca",
        "tls_certificate",
        "tls_private_key",
    ):
        path = getattr(config, name)
        if path is not None and not Path(path).is_file():
            raise ValueError(f"transport.{name}: no such file {path}")
    zconfig = zenoh.Config()
    zconfig.insert_json5("mode", json.dumps(config.mode))
    zconfig.insert_json5("listen/endpoints", json.dumps(list(config.listen)))
    zconfig.insert_json5("connect/endpoints", json.dumps(list(config.connect)))
    zconfig.insert_json5("scouting/multicast/enabled", json.dumps(config.multicast_scouting))
    if config.mode == "peer" and not config.multicast_scouting:
        # peers learn about each other through the endpoints above (gossip), never by broadcast
        zconfig.insert_json5("scouting/gossip/enabled", "true")
    zconfig.insert_json5("transport/link/tx/lease", json.dumps(config.lease_ms))
    zconfig.insert_json5("transport/shared_memory/enabled", json.dumps(config.shared_memory))
    if config.tls_root_ca:
        tls = {"root_ca_certificate": config.tls_root_ca}
        if config.tls_certificate:
            tls |= {
                "listen_certificate": config.tls_certificate,
                "connect_certificate": config.tls_certificate,
            }
        if config.tls_private_key:
            tls |= {
                "listen_private_key": config.tls_private_key,
                "connect_private_key": config.tls_private_key,
            }
        if config.tls_certificate and config.tls_private_key:
            tls["enable_mtls"] = True  # both ends show a certificate the CA signed
        zconfig.insert_json5("transport/link/tls", json.dumps(tls))
    usrpwd = {}
    if config.user is not None:
        usrpwd |= {"user": config.user, "password": config.password()}
    if config.dictionary_file is not None:
        usrpwd["dictionary_file"] = config.dictionary_file
    if usrpwd:
        zconfig.insert_json5("transport/auth/usrpwd", json.dumps(usrpwd))
    return zconfig


def open_session(config: TransportConfig) -> zenoh.Session:
    """Open a session; the caller must close() it (an open session keeps the interpreter alive)."""
    return zenoh.open(zenoh_config(config))


def close_session(session: zenoh.Session) -> None:
    """Close, tolerating zenoh's close timeout (a peer that vanished mid-transfer)."""
    try:
        session.close()
    except zenoh.ZError:
        pass


class Keys:
    """Key expressions of one run."""

    def __init__(self, run: str) -> None:
        self.prefix = f"l2e/{run}"
        self.transitions_all = f"{self.prefix}/transitions/*"
        self.weights = f"{self.prefix}/weights"
        self.announce = f"{self.prefix}/weights/announce"
        self.credits = f"{self.prefix}/credits"
        self.status = f"{self.prefix}/status"
        self.errors_all = f"{self.prefix}/errors/*"
        self.alive_actors = f"{self.prefix}/alive/actor/*"
        self.alive_learner = f"{self.prefix}/alive/learner"

    def transitions(self, actor_id: int) -> str:
        return f"{self.prefix}/transitions/{actor_id}"

    def errors(self, actor_id: int) -> str:
        return f"{self.prefix}/errors/{actor_id}"

    def alive_actor(self, actor_id: int) -> str:
        return f"{self.prefix}/alive/actor/{actor_id}"
