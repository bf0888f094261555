"""Lossy, slow links (reliability fault 3). The test makes two network namespaces joined by a veth pair
(addresses 10.200.X.1/30 and .2/30 exist only inside them, so no traffic leaves the test's namespaces):

* namespace B: a Zenoh router (tests/faults/zenoh_router.py), the sim, the evaluator and the robots, all
  Zenoh clients of the router, as in the router deployment (deploy/);
* namespace A: the server, a client of the router through a TCP proxy in A that adds 100 ms in each
  direction (tests/faults/delay_proxy.py; this kernel has no netem), and nftables dropping 20 % of the
  packets on A's veth, both ways (``numgen random mod 100 < 20 drop``).

The fleet must finish: the server, across the slow lossy link, coordinates both robots to done with
explored ≥ 95 %. Skipped (with the reason) where ``ip netns add`` is not permitted."""

from __future__ import annotations

import contextlib
import json
import shutil
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

from shared.bus.keys import Keys

from ..services.fleet_helpers import RTF, fleet_pids, kill_group, new_fleet, start, wait_for

pytestmark = pytest.mark.slow
HERE = Path(__file__).resolve().parent
WORLD = "thesis-single"
LOSS_PERCENT = 20
DELAY_MS = 100
# 30 + 120 s of earlier waits + this = 450 s, under pytest's 600 s timeout with room for the teardown.
FLEET_DONE_S = 300


def _ip(*args: str, ns: str | None = None) -> None:
    """Run ``ip ARGS`` (in namespace ``ns``: ``ip netns exec NS ARGS``, ARGS then starting with a command)."""
    cmd = ["ip", "netns", "exec", ns, *args] if ns else ["ip", *args]
    subprocess.run(cmd, capture_output=True, text=True, timeout=20, check=True)


class Namespaces:
    """Two namespaces A and B joined by veth, 10.200.X.1/30 (A) and .2/30 (B), loopback up in each."""

    def __init__(self) -> None:
        tag = uuid.uuid4().hex[:6]
        self.a, self.b = f"of{tag}a", f"of{tag}b"
        self.va, self.vb = f"ofv{tag}a", f"ofv{tag}b"
        x = int(tag[:2], 16)
        self.ip_a, self.ip_b = f"10.200.{x}.1", f"10.200.{x}.2"

    def create(self) -> None:
        for ns in (self.a, self.b):
            _ip("netns", "add", ns)
        _ip("link", "add", self.va, "netns", self.a, "type", "veth", "peer", "name", self.vb, "netns", self.b)
        for ns, dev, addr in ((self.a, self.va, self.ip_a), (self.b, self.vb, self.ip_b)):
            _ip("ip", "link", "set", "lo", "up", ns=ns)
            _ip("ip", "addr", "add", f"{addr}/30", "dev", dev, ns=ns)
            _ip("ip", "link", "set", dev, "up", ns=ns)

    def lossy(self, percent: int) -> None:
        """Drop ``percent`` % of the packets in and out of A's veth (nftables, inside A)."""
        rules = "\n".join([
            "table inet oflossy {",
            "  chain lossout {",
            "    type filter hook output priority 0;",
            f'    oifname "{self.va}" numgen random mod 100 < {percent} counter drop',
            "  }",
            "  chain lossin {",
            "    type filter hook input priority 0;",
            f'    iifname "{self.va}" numgen random mod 100 < {percent} counter drop',
            "  }",
            "}",
            "",
        ])
        subprocess.run(["ip", "netns", "exec", self.a, "nft", "-f", "-"], input=rules, text=True,
                       capture_output=True, timeout=20, check=True)

    def drop_counts(self) -> str:
        out = subprocess.run(["ip", "netns", "exec", self.a, "nft", "list", "table", "inet", "oflossy"],
                             capture_output=True, text=True, timeout=20)
        return out.stdout

    def delete(self) -> None:
        for ns in (self.a, self.b):  # deleting a namespace removes its veth end and its nft tables
            subprocess.run(["ip", "netns", "del", ns], capture_output=True, timeout=20)

    def exec_prefix(self, ns: str) -> list[str]:
        return ["ip", "netns", "exec", ns]


@pytest.fixture
def namespaces() -> Namespaces:
    if shutil.which("ip") is None or shutil.which("nft") is None:
        pytest.skip("iproute2 and nftables are needed (deploy/setup.sh installs them)")
    probe = f"ofprobe{uuid.uuid4().hex[:6]}"
    res = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True, timeout=20)
    if res.returncode != 0:
        pytest.skip(f"ip netns add is not permitted here: {res.stderr.strip()}")
    subprocess.run(["ip", "netns", "del", probe], capture_output=True, timeout=20)
    ns = Namespaces()
    try:
        ns.create()
        yield ns
    finally:
        ns.delete()


def _helper(script: str, args: list[str], ns: str, log: Path) -> subprocess.Popen:
    out, err = log.with_suffix(".out").open("w"), log.with_suffix(".err").open("w")
    return subprocess.Popen(["ip", "netns", "exec", ns, sys.executable, str(HERE / script), *args],
                            stdout=out, stderr=err, stdin=subprocess.DEVNULL, start_new_session=True,
                            cwd=HERE.parents[1])


def _ready(log: Path) -> bool:
    return "ready" in log.with_suffix(".out").read_text()


def _last(log: Path, key: str) -> dict | None:
    body = None
    for line in log.with_suffix(".out").read_text().splitlines():
        with contextlib.suppress(ValueError):
            rec = json.loads(line)
            if rec["key"] == key:
                body = rec["body"]
    return body


def test_fleet_finishes_over_a_slow_lossy_link(namespaces: Namespaces, tmp_path: Path, figures) -> None:
    ns, fleet = namespaces, new_fleet()
    keys = Keys(fleet)
    router = f"tcp/{ns.ip_b}:7447"
    client = ["--fleet", fleet, "--mode", "client", "--connect", router]
    procs: dict[str, subprocess.Popen] = {}
    try:
        procs["router"] = _helper("zenoh_router.py", ["--listen", router], ns.b, tmp_path / "router")
        procs["proxy"] = _helper("delay_proxy.py", ["--listen", "127.0.0.1:7448", "--to", f"{ns.ip_b}:7447",
                                                    "--delay-ms", str(DELAY_MS)], ns.a, tmp_path / "proxy")
        wait_for("router and proxy ready", lambda: _ready(tmp_path / "router") and _ready(tmp_path / "proxy"),
                 30)
        ns.lossy(LOSS_PERCENT)
        b, a = ns.exec_prefix(ns.b), ns.exec_prefix(ns.a)
        procs["sim"] = start(["sim", *client, "--world", WORLD, "--rtf", RTF, "--wait-robots", "2",
                              "--wait-for", "evaluator", "--wait-for", "server"], tmp_path / "sim", b)
        procs["evaluator"] = start(["evaluator", *client, "--world", WORLD], tmp_path / "evaluator", b)
        for name in ("r1", "r2"):
            procs[name] = start(["robot", "--name", name, *client], tmp_path / name, b)
        t0 = time.monotonic()
        procs["server"] = start(["server", "--fleet", fleet, "--mode", "client", "--connect",
                                 "tcp/127.0.0.1:7448", "--world", WORLD], tmp_path / "server", a)
        procs["watch"] = _helper("watch_status.py", ["--connect", router, "--key", keys.evaluator_status,
                                                     "--key", keys.server_status], ns.b, tmp_path / "watch")
        watch = tmp_path / "watch"
        wait_for("the server coordinating both robots across the link", lambda: (
            (s := _last(watch, keys.server_status)) and {"r1", "r2"} <= set(s["robots"])), 120, 0.5)
        t_coord = time.monotonic()
        done = wait_for("the fleet done", lambda: (m := _last(watch, keys.evaluator_status))
                        and m["fleet_done"] and m, FLEET_DONE_S, 1.0)
        t_done = time.monotonic()
        status = _last(watch, keys.server_status)
        drops = ns.drop_counts()
        for name in ("sim", "evaluator", "r1", "r2", "server"):
            assert procs[name].poll() is None, (tmp_path / f"{name}.err").read_text()[-2000:]
    finally:
        for p in procs.values():
            kill_group(p)
    assert done["explored_percent"] >= 95.0, done
    assert "counter packets 0 " not in drops, drops  # the rules dropped packets, both ways
    assert not fleet_pids(fleet)
    dropped = [int(w) for w in drops.split("packets ")[1:] for w in [w.split()[0]]]
    figures(explored_final=done["explored_percent"], time_to_explore_sim_s=done["sim_s"],
            coordinated_after_wall_s=round(t_coord - t0, 1), done_after_wall_s=round(t_done - t0, 1),
            packets_dropped=dropped,
            frames_merged={n: r["frames_merged"] for n, r in status["robots"].items()},
            server_known_voxels=status["known_voxels"], server_cycles=status["cycle_timing"].get("cycles"))
