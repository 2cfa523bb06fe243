"""The evaluation cockpit in the browser (report Section VIII): docs/cockpit.md."""

PILOT_INPUT_TOPIC = "/cockpit/pilot_input"  # the page's forces (tifs_msgs/PilotForces), read by pilot_source
STATION = "safety_pilot"  # the page's DISENGAGE button: the safety pilot's dump (Disengage.srv)
