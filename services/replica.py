"""Which replica of a docker-compose service this container is (``docker-compose up --scale robot=N``).

Compose names a scaled service's containers ``<project>_robot_1``, ``_2``, ... (``<project>-robot-1`` with
Compose v2), but the container's host name is its id, so a robot cannot be named after it in a way the
router's access rules know. Docker's DNS server (``127.0.0.11`` in every container on a Compose network)
answers a reverse lookup of the container's address with that name: ``<project>_robot_3.<network>``.
``/etc/hosts`` maps the address back to the id, so the lookup is sent to the DNS server itself, with a
minimal DNS query (RFC 1035) rather than ``gethostbyaddr``.
"""

from __future__ import annotations

import re
import secrets
import socket
import struct
from pathlib import Path

RESOLV_CONF = Path("/etc/resolv.conf")
DNS_PORT = 53
TYPE_PTR = 12
CLASS_IN = 1
_NUMBER = re.compile(r"[-_](\d+)$")


class ReplicaError(Exception):
    """The replica number cannot be found (not in a Compose container, or no DNS answer)."""


def replica_number(
    address: str | None = None, server: tuple[str, int] | None = None, timeout_s: float = 2.0
) -> int:
    """Return this container's replica number N, from the Compose container name ``..._robot_N``.

    ``address`` defaults to this host's address, ``server`` to the first name server of /etc/resolv.conf."""
    address = address or socket.gethostbyname(socket.gethostname())
    server = server or (first_nameserver(), DNS_PORT)
    names = reverse_lookup(address, server, timeout_s)
    for name in names:
        m = _NUMBER.search(name.split(".")[0])
        if m:
            return int(m.group(1))
    raise ReplicaError(
        f"{address} resolves to {', '.join(names) or 'no name'} at {server[0]}: not a scaled docker-compose "
        "container (name <project>_<service>_<N>)"
    )


def first_nameserver(resolv_conf: Path = RESOLV_CONF) -> str:
    """Return the first ``nameserver`` of resolv.conf."""
    try:
        for line in resolv_conf.read_text().splitlines():
            fields = line.split()
            if len(fields) >= 2 and fields[0] == "nameserver":
                return fields[1]
    except OSError as exc:
        raise ReplicaError(f"cannot read {resolv_conf}: {exc}") from None
    raise ReplicaError(f"no nameserver in {resolv_conf}")


def reverse_lookup(address: str, server: tuple[str, int], timeout_s: float = 2.0) -> list[str]:
    """Return the PTR names the DNS server at ``server`` gives for the IPv4 ``address``."""
    try:
        octets = [int(part) for part in address.split(".")]
    except ValueError:
        octets = []
    if len(octets) != 4 or not all(0 <= o <= 255 for o in octets):
        raise ReplicaError(f"not an IPv4 address: {address!r}")
    qname = ".".join(str(o) for o in reversed(octets)) + ".in-addr.arpa"
    qid = secrets.randbelow(1 << 16)
    query = struct.pack("!HHHHHH", qid, 0x0100, 1, 0, 0, 0) + encode_name(qname) + struct.pack(
        "!HH", TYPE_PTR, CLASS_IN
    )
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.settimeout(timeout_s)
        try:
            sock.sendto(query, server)
            while True:
                reply, _ = sock.recvfrom(4096)
                if len(reply) >= 2 and struct.unpack("!H", reply[:2])[0] == qid:
                    break
        except OSError as exc:
            raise ReplicaError(f"no DNS answer from {server[0]} for {address}: {exc}") from None
    return ptr_names(reply)


def encode_name(name: str) -> bytes:
    """Return ``name`` in DNS wire format (length-prefixed labels, then a zero byte)."""
    out = b""
    for label in name.rstrip(".").split("."):
        raw = label.encode("ascii")
        if not 0 < len(raw) < 64:
            raise ReplicaError(f"bad DNS label in {name!r}")
        out += bytes([len(raw)]) + raw
    return out + b"\0"


def ptr_names(message: bytes) -> list[str]:
    """Return the PTR records' names in a DNS response (empty when it has none)."""
    try:
        _, flags, qdcount, ancount, _, _ = struct.unpack("!HHHHHH", message[:12])
        if flags & 0x000F:  # RCODE: an error, such as NXDOMAIN
            return []
        pos = 12
        for _ in range(qdcount):
            _, pos = decode_name(message, pos)
            pos += 4
        names = []
        for _ in range(ancount):
            _, pos = decode_name(message, pos)
            rtype, _, _, rdlength = struct.unpack("!HHIH", message[pos : pos + 10])
            pos += 10
            if rtype == TYPE_PTR:
                names.append(decode_name(message, pos)[0])
            pos += rdlength
        return names
    except (struct.error, IndexError, UnicodeDecodeError) as exc:
        raise ReplicaError(f"malformed DNS answer: {exc}") from None


def decode_name(message: bytes, pos: int) -> tuple[str, int]:
    """Return (the name at ``pos``, the position after it), following compression pointers."""
    labels: list[str] = []
    end = None
    for _ in range(128):  # a loop of pointers ends here
        length = message[pos]
        if length >= 0xC0:
            if end is None:
                end = pos + 2
            pos = ((length & 0x3F) << 8) | message[pos + 1]
            continue
        if length == 0:
            return ".".join(labels), (pos + 1 if end is None else end)
        labels.append(message[pos + 1 : pos + 1 + length].decode("ascii"))
        pos += 1 + length
    raise ReplicaError("malformed DNS name (pointer loop)")
