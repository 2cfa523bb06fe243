"""A TCP relay that delays the bytes it forwards: a link of fixed one-way latency, where the kernel has no
netem qdisc (``tc qdisc ... netem`` answers "Specified qdisc kind is unknown" on this project's machines).

``python delay_relay.py --listen HOST:PORT --to HOST:PORT --delay 0.05`` accepts connections on ``--listen``,
opens one to ``--to`` for each, and forwards every chunk read, in each direction, ``--delay`` seconds after it
was read, in order. The bytes are passed through untouched (TLS stays end to end between the peers: the
relay sees ciphertext only). Nagle is off on both sides, so a chunk is not held back for another.

SIGUSR1 switches the delay off (the bytes pass at once) and SIGUSR2 on again, so one flight can have the
delay for a while only (the bytes read before a switch keep their due time, and the order stays).
It prints ``{"event": "ready", ...}`` when it listens, and on SIGTERM or SIGINT ``{"event": "stopped", ...}``
with the connections made, the bytes forwarded each way, and the lateness of its writes behind their due time
(p50, p99, max [ms]): the delay it added beyond the one asked for (the event loop's own scheduling).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import signal
import socket
import sys


def _addr(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    return host.strip("[]"), int(port)


class Relay:
    def __init__(self, target: tuple[str, int], delay: float):
        self.target, self.delay, self.delay_on = target, delay, delay
        self.connections = 0
        self.bytes = {"down": 0, "up": 0}  # down: listener side to target, up: back
        self.lateness: list[float] = []

    async def _pipe(self, reader, writer, way: str) -> None:
        loop = asyncio.get_running_loop()
        queue: asyncio.Queue = asyncio.Queue()

        async def intake() -> None:
            try:
                while data := await reader.read(65536):
                    queue.put_nowait((loop.time() + self.delay, data))
            except (ConnectionError, OSError):
                pass
            queue.put_nowait((None, b""))

        async def out() -> None:
            while True:
                due, data = await queue.get()
                if due is None:
                    break
                wait = due - loop.time()
                if wait > 0:
                    await asyncio.sleep(wait)
                self.lateness.append(max(0.0, loop.time() - due))
                writer.write(data)
                self.bytes[way] += len(data)
                await writer.drain()

        task = asyncio.ensure_future(intake())
        try:
            await out()
        except (ConnectionError, OSError):
            pass
        finally:
            task.cancel()
            writer.close()

    async def handle(self, client_r, client_w) -> None:
        self.connections += 1
        try:
            server_r, server_w = await asyncio.open_connection(*self.target)
        except OSError:
            client_w.close()
            return
        for w in (client_w, server_w):
            w.get_extra_info("socket").setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        try:
            await asyncio.gather(self._pipe(client_r, server_w, "down"), self._pipe(server_r, client_w, "up"))
        except asyncio.CancelledError:  # the relay stops: both sides are closed by their pipes
            pass

    def summary(self) -> dict:
        lat = sorted(self.lateness)

        def pct(p: float) -> float:
            return round(1e3 * lat[min(len(lat) - 1, int(p * len(lat)))], 3) if lat else float("nan")

        return {
            "connections": self.connections,
            "bytes_down": self.bytes["down"],
            "bytes_up": self.bytes["up"],
            "writes": len(lat),
            "late_ms_p50": pct(0.5),
            "late_ms_p99": pct(0.99),
            "late_ms_max": round(1e3 * lat[-1], 3) if lat else float("nan"),
        }


async def serve(listen: tuple[str, int], target: tuple[str, int], delay: float, off: bool = False) -> dict:
    relay = Relay(target, delay)
    if off:
        relay.delay = 0.0
    server = await asyncio.start_server(relay.handle, *listen)
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for s in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(s, stop.set)
    loop.add_signal_handler(signal.SIGUSR1, lambda: setattr(relay, "delay", 0.0))
    loop.add_signal_handler(signal.SIGUSR2, lambda: setattr(relay, "delay", relay.delay_on))
    print(json.dumps({"event": "ready", "listen": f"{listen[0]}:{listen[1]}", "delay_s": delay}), flush=True)
    await stop.wait()
    server.close()
    return relay.summary()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--listen", required=True, help="HOST:PORT to accept connections on")
    p.add_argument("--to", required=True, help="HOST:PORT to forward them to")
    p.add_argument("--delay", type=float, required=True, help="[s] one-way delay added in each direction")
    p.add_argument("--off", action="store_true", help="start with the delay off (SIGUSR2 switches it on)")
    args = p.parse_args(argv)
    if not 0.0 <= args.delay <= 10.0:
        print(f"delay_relay: --delay {args.delay}: expected 0 to 10 s", file=sys.stderr)
        return 2
    summary = asyncio.run(serve(_addr(args.listen), _addr(args.to), args.delay, args.off))
    print(json.dumps({"event": "stopped", **summary}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
