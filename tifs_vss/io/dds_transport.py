"""The DDS transport of the project's processes: user data over UDPv4 loopback, never through Fast DDS's shared
memory (the profile ``fastdds_profile.xml`` beside this module).

A Fast DDS shared-memory port is guarded by an interprocess mutex that its reader's listener thread takes for each
message; a reader killed or stopped while it holds it makes every writer to that port wait out Fast DDS's 1-s lock
timeout on a publish. rmw_fastrtps adds the shared-memory transport itself when the discovery range is LOCALHOST,
so the profile instead gives every participant a UDPv4 loopback locator for its user data: no reader announces a
shared-memory port, and no writer opens one. Why and what it measured: docs/reliability.md.
"""

from __future__ import annotations

import os
from pathlib import Path

VARIABLE = "FASTDDS_DEFAULT_PROFILES_FILE"  # read by Fast DDS when the first participant is created
PROFILE = Path(__file__).with_name("fastdds_profile.xml")


def use_project_transport(environ: dict[str, str] | None = None) -> str:
    """Before rclpy.init (and before starting child processes): the project's Fast DDS profile, unless the user
    named a profile file of their own. Returns the profile file in effect."""
    env = os.environ if environ is None else environ
    return env.setdefault(VARIABLE, str(PROFILE))
