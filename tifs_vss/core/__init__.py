"""Pure core of the VSS: physics and every block as plain classes, and the batch simulator; never imports rclpy.
One folder per layer: contract, physics, blocks, design, data, sim, planner (docs/architecture.md, the core's map)."""
