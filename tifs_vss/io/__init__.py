"""Data in and out of the VSS: the one CDR codec and the nodes' compiled wire path, message definitions, the
record-message converter, rosbag2 MCAP bags and the Zenoh link layer (report Section VIII, the data system)."""
