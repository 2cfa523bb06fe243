"""Running a campaign's tasks (:mod:`tifs_vss.core.sim.campaign`): serially in this process (the oracle), or on
``dask.distributed`` (a LocalCluster here, or a running scheduler), each row streamed to the store as its task
finishes. The store (``results.jsonl``, one JSON object a line, beside ``campaign.json``), its crash safety and
resuming by task key: docs/batch.md.

dask.distributed is imported where a cluster is used: the serial runner and every ``tifs`` command start
without it.
"""

from __future__ import annotations

import json
import os
import traceback
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

from ..core.contract.config import ConfigError
from ..core.sim import campaign as campaign_mod

STORE = "results.jsonl"
META = "campaign.json"


class Store:
    """The rows of one campaign in ``directory`` (docs/batch.md): ``keys``, ``rows()``, ``append(row)``."""

    def __init__(self, directory: str | Path, campaign: campaign_mod.Campaign):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.path = self.directory / STORE
        meta = {"name": campaign.name, "file": campaign.file, "fingerprint": campaign.fingerprint}
        meta["tasks"] = len(campaign.tasks)
        mp = self.directory / META
        if mp.exists():
            old = json.loads(mp.read_text())
            if old.get("fingerprint") != campaign.fingerprint:
                raise ConfigError(
                    str(mp),
                    "fingerprint",
                    old.get("fingerprint"),
                    f"this campaign's {campaign.fingerprint} "
                    "(the store holds another campaign's tasks: give another -o DIR)",
                )
        else:
            mp.write_text(json.dumps(meta, indent=1) + "\n")
        self._rows: dict[str, dict[str, Any]] = {}
        self._recover()
        self._file = self.path.open("a", encoding="utf-8")

    def _recover(self) -> None:
        """Read the rows; cut off a partial last line (a run killed while writing it)."""
        if not self.path.exists():
            return
        data = self.path.read_bytes()
        good = data.rfind(b"\n") + 1
        for line in data[:good].splitlines():
            if line.strip():
                row = json.loads(line)
                self._rows.setdefault(row["key"], row)
        if good < len(data):
            with self.path.open("r+b") as f:
                f.truncate(good)

    @property
    def keys(self) -> set[str]:
        return set(self._rows)

    def rows(self) -> list[dict[str, Any]]:
        """Every row, in the order the tasks finished."""
        return list(self._rows.values())

    def append(self, row: dict[str, Any]) -> bool:
        """Write ``row`` unless its key is stored already; True when written."""
        if row["key"] in self._rows:
            return False
        self._file.write(json.dumps(row, allow_nan=False, separators=(",", ":")) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self._rows[row["key"]] = row
        return True

    def close(self) -> None:
        self._file.close()


def fly(task: campaign_mod.Task) -> dict[str, Any]:
    """The row of ``task``, or a row with ``error`` when the flight raised (a condition that does not trim, a
    gain file that does not fit): a result of the task, as deterministic as its numbers."""
    try:
        return campaign_mod.run_task(task)
    except Exception as exc:  # any failure of the flight is this task's result
        last = traceback.extract_tb(exc.__traceback__)[-1]
        return {
            "key": task.key,
            "index": task.index,
            **task.point(),
            "members": task.members,
            "error": f"{type(exc).__name__}: {exc} ({Path(last.filename).name}:{last.lineno})",
        }


def run_serial(tasks: Iterable[campaign_mod.Task], on_row: Callable[[dict[str, Any]], None]) -> None:
    """Fly the tasks one after the other in this process: the oracle of the distributed run."""
    for t in tasks:
        on_row(fly(t))


def check_scheduler(address: str) -> str:
    """``tcp://host:port`` (or ``tls://``, ``ws://``) or ConfigError."""
    scheme, _, rest = address.partition("://")
    host, _, port = rest.rpartition(":")
    if scheme not in ("tcp", "tls", "ws", "wss") or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError("<command line>", "--scheduler", address, "an address tcp://host:port (8786 by default)")
    return address


def connect(scheduler: str | None, workers: int) -> tuple[Any, Any]:
    """(client, cluster or None): a client of the scheduler at ``scheduler``, or of a LocalCluster of
    ``workers`` single-threaded worker processes on 127.0.0.1 (every port on loopback)."""
    from dask.distributed import Client, LocalCluster

    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",  # its HTTP endpoints on loopback, a free port (Dask's default: all)
            silence_logs=40,
        )
        return Client(cluster), cluster
    try:
        return Client(check_scheduler(scheduler), timeout="20s"), None
    except (OSError, TimeoutError) as exc:
        raise ConfigError("<command line>", "--scheduler", scheduler, f"a running scheduler ({exc})") from None


def run_distributed(
    tasks: list[campaign_mod.Task], on_row: Callable[[dict[str, Any]], None], client: Any
) -> list[campaign_mod.Task]:
    """Submit every task to ``client``'s cluster and pass each row to ``on_row`` as its task finishes. A task
    whose worker is lost is flown again on another (the scheduler's own retry); the tasks the cluster gave up
    on (a task that killed every worker it ran on) are returned, not written."""
    from dask.distributed import as_completed

    futures = {client.submit(fly, t, key=f"tifs-campaign-{t.key}", pure=False): t for t in tasks}
    lost = []
    for fut in as_completed(futures):
        if fut.status == "finished":
            on_row(fut.result())
        else:
            lost.append(futures[fut])
        fut.release()
    return lost


def serial_map(fn: Callable[[Any], Any], items: Sequence[Any]) -> list[Any]:
    """``fn`` over ``items`` in this process, in order: the oracle of :func:`cluster_map`."""
    return [fn(x) for x in items]


def cluster_map(client: Any) -> Callable[..., list[Any]]:
    """A map over ``client``'s cluster: ``map(fn, items)`` submits one task per item and returns the results in
    the order of ``items``. A task that raised raises here, as it would have serially; one the cluster gave up
    on (it killed every worker it ran on) is a one-line error."""

    def run(fn: Callable[[Any], Any], items: Sequence[Any]) -> list[Any]:
        futures = client.map(fn, list(items), pure=False)
        try:
            return client.gather(futures)
        except Exception as exc:
            if type(exc).__name__ != "KilledWorker":
                raise
            raise ConfigError(
                "<command line>", "--workers", "cluster", f"workers that survive the task ({exc})"
            ) from None
        finally:
            for fut in futures:
                fut.release()

    return run
