"""services/replica.py: a scaled Compose container's replica number from a reverse DNS lookup, asked of a
fake DNS server on loopback that answers as Docker's does (``<project>_robot_3.<network>``)."""

from __future__ import annotations

import socket
import struct
import threading
from collections.abc import Iterator

import pytest

from services.replica import (
    ReplicaError,
    decode_name,
    encode_name,
    first_nameserver,
    ptr_names,
    replica_number,
    reverse_lookup,
)

TIMEOUT_S = 2.0


def _answer(query: bytes, names: list[str], rcode: int = 0) -> bytes:
    """A DNS response to ``query`` with one PTR record per name; the owner name is a compression pointer."""
    qid = query[:2]
    qend = 12 + query[12:].index(b"\0") + 1 + 4
    header = qid + struct.pack("!HHHHH", 0x8180 | rcode, 1, len(names), 0, 0)
    answers = b"".join(
        b"\xc0\x0c" + struct.pack("!HHIH", 12, 1, 600, len(encode_name(n))) + encode_name(n) for n in names
    )
    return header + query[12:qend] + answers


class FakeDns:
    """Answers every query on a loopback UDP port; ``names`` and ``rcode`` say what, ``mute`` says nothing."""

    def __init__(self) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.address = self.sock.getsockname()
        self.names: list[str] = []
        self.rcode = 0
        self.mute = False
        self.questions: list[str] = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        while not self.stop.is_set():
            try:
                query, peer = self.sock.recvfrom(512)
            except TimeoutError:
                continue
            self.questions.append(decode_name(query, 12)[0])
            if not self.mute:
                self.sock.sendto(b"\x00\x00junk", peer)  # another query's id: ignored
                self.sock.sendto(_answer(query, self.names, self.rcode), peer)


@pytest.fixture
def dns() -> Iterator[FakeDns]:
    server = FakeDns()
    yield server
    server.stop.set()
    server.thread.join(timeout=TIMEOUT_S)
    server.sock.close()


@pytest.mark.parametrize(
    ("name", "number"),
    [("octofleet_robot_3.octofleet_default.", 3), ("octofleet-robot-12.octofleet_default", 12),
     ("main_robot_1", 1)],
    ids=["compose-v1", "compose-v2", "no-network"],
)
def test_the_container_name_gives_the_replica_number(dns: FakeDns, name: str, number: int) -> None:
    dns.names = [name]
    assert replica_number("172.18.0.5", dns.address, TIMEOUT_S) == number
    assert dns.questions[-1] == "5.0.18.172.in-addr.arpa"


def test_a_name_without_a_number_or_no_name_is_an_error(dns: FakeDns) -> None:
    dns.names = ["3f2a9c1b7d4e.bridge"]
    with pytest.raises(ReplicaError, match="3f2a9c1b7d4e.bridge"):
        replica_number("10.0.0.2", dns.address, TIMEOUT_S)
    dns.names, dns.rcode = [], 3  # NXDOMAIN
    with pytest.raises(ReplicaError, match="no name"):
        replica_number("10.0.0.2", dns.address, TIMEOUT_S)


def test_no_answer_is_an_error_after_the_timeout(dns: FakeDns) -> None:
    dns.mute = True
    with pytest.raises(ReplicaError, match="no DNS answer"):
        reverse_lookup("10.0.0.2", dns.address, 0.3)


@pytest.mark.parametrize("address", ["::1", "10.0.0", "10.0.0.256", "robot"])
def test_only_ipv4_addresses_are_looked_up(address: str) -> None:
    with pytest.raises(ReplicaError, match="IPv4"):
        reverse_lookup(address, ("127.0.0.1", 9), TIMEOUT_S)


def test_malformed_answers_are_errors() -> None:
    with pytest.raises(ReplicaError, match="malformed"):
        ptr_names(b"\x00\x01\x81\x80\x00\x01\x00\x01")
    loop = b"\x00" * 12 + b"\xc0\x0c"
    with pytest.raises(ReplicaError, match="loop"):
        decode_name(loop, 12)


def test_first_nameserver(tmp_path) -> None:
    conf = tmp_path / "resolv.conf"
    conf.write_text("# Docker\nsearch lan\nnameserver 127.0.0.11\nnameserver 8.8.8.8\noptions ndots:0\n")
    assert first_nameserver(conf) == "127.0.0.11"
    conf.write_text("search lan\n")
    with pytest.raises(ReplicaError, match="no nameserver"):
        first_nameserver(conf)
    with pytest.raises(ReplicaError, match="cannot read"):
        first_nameserver(tmp_path / "missing")
