"""An operator's console for one lifecycle node, run on the node's host (its DDS stays on that loopback):
brings the node up through its lifecycle services, then answers requests for its diagnostics.

``python lifecycle_console.py NODE`` waits for ``/NODE/get_state``, runs configure and activate (the steps
docs/zenoh.md gives for the telemetry downlink, as the rig does for its nodes) and prints
``{"event": "active", ...}`` (or ``{"event": "failed", ...}`` and exits 1). Then each line on stdin is a
request: ``diag`` prints ``{"event": "diag", "values": {...}}`` with the node's latest /diagnostics,
``diag KEY=VALUE`` first waits (up to 60 s) until that diagnostic has that value; end of input exits.
"""

from __future__ import annotations

import json
import sys
import time

from tifs_vss.rig.graph_client import GraphClient, wait_for


def say(event: str, **values) -> None:
    print(json.dumps({"event": event, **values}, default=str), flush=True)


def main(argv: list[str]) -> int:
    node = argv[1]
    with GraphClient(f"console_{node}") as client:
        if not wait_for(lambda: client.get_state(node, 0.5) == "unconfigured", 60.0):
            say("failed", why=f"{node} did not answer its lifecycle services within 60 s")
            return 1
        for transition in ("configure", "activate"):
            if not client.change_state(node, transition, 30.0):
                say("failed", why=f"{transition}: {(client.diagnostic(node) or {}).get('message')}")
                return 1
        say("active", node=node)
        for line in sys.stdin:
            words = line.split()
            if not words or words[0] != "diag":
                continue
            if len(words) > 1:
                key, _, value = words[1].partition("=")
                end = time.monotonic() + 60.0
                while (client.diagnostic(node) or {}).get(key) != value and time.monotonic() < end:
                    time.sleep(0.05)
            else:  # a fresh report, not one from before the request
                before = client.diagnostic(node)
                wait_for(lambda b=before: client.diagnostic(node) not in (None, b), 10.0)
            say("diag", values=client.diagnostic(node))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
