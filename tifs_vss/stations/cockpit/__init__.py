"""The evaluation cockpit in the browser (report Section VIII): docs/cockpit.md."""

STATION = "safety_pilot"  # the page's DISENGAGE button: the safety pilot's dump (Disengage.srv)
