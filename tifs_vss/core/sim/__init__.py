"""Flying the blocks without ROS: scenarios and their input player, the one block factory, the batch simulator
in the frame order of docs/architecture.md, and Monte Carlo campaigns of batch flights."""
