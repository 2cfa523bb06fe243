"""``tifs rig`` flown without engaging the VSS, for the rig-latency benchmark (docs/performance.md, "Rig latency")::

    python bench/rig_disengaged.py --scenario NAME --clock realtime [--out DIR] [--no-record]

The same rig in every other respect (:class:`tifs_vss.rig.bringup.Rig`: every node its own process, the recorder, the
monitor, summary.json): the graph is brought up, found healthy and released, but the engage request is not made.
The whole chain still runs every frame -- pilot source, feel system, model computer, model following (surface
commands), safety trip, servo emulator (which then follows the safety pilot), airframe -- so the latency from the
pilot-force sample to the surface command at the servo emulator is the same path. ``tifs bench rig_latency`` uses
it when the engaged real-time run stops before the benchmark's duration (a refused engage or a trip), so that the
latency distribution still covers the duration; the engaged run's result is reported beside it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tifs_vss.core.sim import scenario as scenario_mod
from tifs_vss.rig import bringup as rig_mod
from tifs_vss.rig import description as rig_description


class DisengagedRig(rig_mod.Rig):
    """A rig that never asks the safety trip to engage."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.engage_grace_frames = self.scenario.n_frames + 1  # no "not engaged by frame ..." stop

    def engage(self) -> None:
        self.say("benchmark: not engaging (the chain runs disengaged; the servos follow the safety pilot)")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", required=True)
    p.add_argument("--clock", default="realtime", choices=rig_description.CLOCKS)
    p.add_argument("--out")
    p.add_argument("--no-record", action="store_true")
    a = p.parse_args(argv)
    desc = rig_description.load()
    sc = scenario_mod.load(a.scenario)
    r = DisengagedRig(desc, sc, clock=a.clock, out_dir=Path(a.out) if a.out else None, record=not a.no_record)
    return r.run()


if __name__ == "__main__":
    sys.exit(main())
