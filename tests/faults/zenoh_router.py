"""A Zenoh router for the fault tests (no zenohd binary is installed):
``python zenoh_router.py --listen tcp/HOST:PORT [--config FILE.json5] [--set KEY=JSON ...]``. It runs the
router of eclipse-zenoh's Python package with the given config (e.g. deploy/zenoh-acl/zenohd-secure.json5)
until SIGTERM/SIGINT, and prints "ready" once open."""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading

import zenoh


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--listen", required=True)
    p.add_argument("--config", default=None)
    p.add_argument("--set", action="append", default=[], metavar="KEY=JSON", help="override a config entry")
    args = p.parse_args()
    conf = zenoh.Config.from_file(args.config) if args.config else zenoh.Config()
    for item in args.set:
        key, value = item.split("=", 1)
        conf.insert_json5(key, value)
    for key, value in {"mode": "router", "listen/endpoints": [args.listen],
                       "scouting/multicast/enabled": False, "transport/shared_memory/enabled": False}.items():
        conf.insert_json5(key, json.dumps(value))
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    session = zenoh.open(conf)
    print("ready", flush=True)
    try:
        stop.wait()
    finally:
        session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
