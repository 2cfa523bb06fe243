"""The stations off the VSS host and the live views: the servo box, the ground station, the Zenoh link between
them and its certificates, the evaluation cockpit and the Foxglove bridge (report Section VIII)."""
