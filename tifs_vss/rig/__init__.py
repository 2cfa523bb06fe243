"""The rig: the node graph run over DDS, its description, processes, lifecycle bring-up, monitor and graph
client, the recorder and the replayer, the pre-flight doctor and the test domains' lock (report Section VIII)."""
