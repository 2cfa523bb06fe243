"""The stations off the VSS host and the live views: the servo box, the ground station, the link check tool and
the links' certificates, the evaluation cockpit and the Foxglove bridge (report Section VIII)."""
