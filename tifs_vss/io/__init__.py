"""Data in and out of the VSS without a ROS runtime: rosbag2 MCAP bags, the CDR codec and the record-message
converter (report Section VIII, the data system)."""
