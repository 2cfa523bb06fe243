"""The variable-stability system of the Total In-Flight Simulator (AFFDL-TR-72-39) on ROS 2.

The folders, from the bottom up: ``core`` (pure physics and every VSS block, never rclpy), ``io`` (the CDR codec,
bags, the Zenoh link layer), ``nodes`` (thin rclpy nodes), ``rig``, ``reduction``, ``stations`` and ``cli`` (the
``tifs`` command); docs/architecture.md has the map."""

__version__ = "0.1.0"
