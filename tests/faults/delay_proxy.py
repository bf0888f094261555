"""A TCP proxy that delays every byte by a fixed time in each direction (no netem on this kernel):
``python delay_proxy.py --listen HOST:PORT --to HOST:PORT --delay-ms 100``. Order and throughput are kept;
only latency is added. It prints "ready" once listening and runs until SIGTERM/SIGINT."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import signal
import sys
import time


async def _pipe(reader: asyncio.StreamReader, writer: asyncio.StreamWriter, delay_s: float) -> None:
    """Copy reader to writer, each chunk ``delay_s`` after it was read."""
    queue: asyncio.Queue[tuple[float, bytes]] = asyncio.Queue()

    async def read() -> None:
        while data := await reader.read(65536):
            queue.put_nowait((time.monotonic() + delay_s, data))
        queue.put_nowait((time.monotonic() + delay_s, b""))

    async def write() -> None:
        while True:
            due, data = await queue.get()
            await asyncio.sleep(max(0.0, due - time.monotonic()))
            if not data:
                break
            writer.write(data)
            await writer.drain()

    try:
        await asyncio.gather(read(), write())
    except (ConnectionError, OSError):
        pass
    finally:
        with contextlib.suppress(Exception):
            writer.close()


async def serve(listen: tuple[str, int], to: tuple[str, int], delay_s: float, stop: asyncio.Event) -> None:
    async def on_client(cr: asyncio.StreamReader, cw: asyncio.StreamWriter) -> None:
        try:
            ur, uw = await asyncio.open_connection(*to)
        except OSError:
            cw.close()
            return
        await asyncio.gather(_pipe(cr, uw, delay_s), _pipe(ur, cw, delay_s))

    server = await asyncio.start_server(on_client, *listen)
    print("ready", flush=True)
    async with server:
        await stop.wait()


def _addr(text: str) -> tuple[str, int]:
    host, port = text.rsplit(":", 1)
    return host, int(port)


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--listen", type=_addr, required=True)
    p.add_argument("--to", type=_addr, required=True)
    p.add_argument("--delay-ms", type=float, default=100.0)
    args = p.parse_args()

    async def run() -> None:
        stop = asyncio.Event()
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGTERM, signal.SIGINT):
            loop.add_signal_handler(sig, stop.set)
        await serve(args.listen, args.to, args.delay_ms / 1000.0, stop)

    asyncio.run(run())
    return 0


if __name__ == "__main__":
    sys.exit(main())
