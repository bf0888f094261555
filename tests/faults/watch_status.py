"""Poll Zenoh queryables from inside a network namespace the test process cannot reach: ``python
watch_status.py --connect EP --key KEY [--key KEY ...] [--period-s 1]`` prints one JSON line per reply,
``{"key": KEY, "t": wall_s, "body": ...}``, until SIGTERM."""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time

from services.bus.zenoh_bus import ZenohBus, ZenohBusSettings


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--connect", required=True)
    p.add_argument("--key", action="append", required=True)
    p.add_argument("--period-s", type=float, default=1.0)
    args = p.parse_args()
    stop = threading.Event()
    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, lambda *_: stop.set())
    with ZenohBus(ZenohBusSettings(mode="client", listen=(), connect=(args.connect,))) as bus:
        while not stop.wait(args.period_s):
            for key in args.key:
                for sample in bus.get(key, timeout_s=2.0):
                    try:
                        body = json.loads(sample.payload)
                    except ValueError:
                        continue
                    print(json.dumps({"key": key, "t": time.time(), "body": body}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
