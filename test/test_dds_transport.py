"""User data between the project's processes goes over UDP loopback, never through a Fast DDS shared-memory port
(tifs_vss/io/dds_transport.py, docs/reliability.md): rmw_fastrtps adds the shared-memory transport whenever the
discovery range is LOCALHOST, and a reader killed or frozen while it holds its port's mutex made each writer to it
wait out a 1-s lock timeout per publish. Real processes over real DDS; the mapped ports are read from /proc."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from tifs_vss.io import dds_transport

READER = """
import sys, time
{setup}
import rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("transport_reader")
got = []
node.create_subscription(String, "/transport_check", lambda m: got.append(m.data), 10)
end = time.monotonic() + 60
while len(got) < 20 and time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
print("received", len(got), flush=True)
sys.stdin.readline()  # held open until the test has read this process's mappings
"""

WRITER = """
{setup}
import rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("transport_writer")
pub = node.create_publisher(String, "/transport_check", 10)
while True:
    pub.publish(String(data="x"))
    rclpy.spin_once(node, timeout_sec=0.02)
"""

IN_PROCESS = "from tifs_vss.io import dds_transport; dds_transport.use_project_transport()"


def _shm_ports(pid: int) -> set[str]:
    """The Fast DDS shared-memory ports a process has mapped (its own and its peers')."""
    lines = Path(f"/proc/{pid}/maps").read_text().splitlines()
    return {ln.split()[-1] for ln in lines if "/dev/shm/fastdds_port" in ln}


def _exchange(env: dict[str, str], setup: str = "") -> tuple[set[str], set[str]]:
    """A writer and a reader process; once the reader has 20 messages, the ports each has mapped."""
    reader = subprocess.Popen(
        [sys.executable, "-c", READER.format(setup=setup)], env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE
    )
    writer = subprocess.Popen([sys.executable, "-c", WRITER.format(setup=setup)], env=env)
    try:
        line = reader.stdout.readline().decode()
        assert line.startswith("received 20"), line
        return _shm_ports(writer.pid), _shm_ports(reader.pid)
    finally:
        writer.kill()
        reader.kill()
        writer.wait(10)
        reader.wait(10)


def test_the_project_profile_keeps_user_data_out_of_shared_memory(ros_env):
    assert ros_env[dds_transport.VARIABLE] == str(dds_transport.PROFILE)  # set by conftest, as by `tifs` and run.py
    writer, reader = _exchange(ros_env)
    assert writer == set() and reader == set()


def test_a_node_process_sets_the_profile_itself_when_the_environment_has_none(ros_env):
    env = {k: v for k, v in ros_env.items() if k != dds_transport.VARIABLE}
    writer, reader = _exchange(env, setup=IN_PROCESS)
    assert writer == set() and reader == set()


def test_without_the_profile_rmw_fastrtps_uses_shared_memory_on_localhost(ros_env, tmp_path):
    """The control: the check above can fail. A profile file without a default profile leaves rmw_fastrtps's
    LOCALHOST transports as they are, shared memory first."""
    plain = tmp_path / "plain.xml"
    plain.write_text(
        '<?xml version="1.0"?><dds xmlns="http://www.eprosima.com"><profiles>'
        '<participant profile_name="plain"><rtps/></participant></profiles></dds>'
    )
    writer, reader = _exchange(dict(ros_env, **{dds_transport.VARIABLE: str(plain)}))
    assert writer | reader, "no shared-memory port mapped without the profile"


def test_a_users_own_profile_file_is_kept():
    env = {dds_transport.VARIABLE: "/etc/my_fastdds.xml"}
    assert dds_transport.use_project_transport(env) == "/etc/my_fastdds.xml"
    assert dds_transport.use_project_transport({}) == str(dds_transport.PROFILE)
