# The evaluation cockpit in the browser (report Section VIII, Figures 8.1 and 8.2; docs/cockpit.md): the PIFAX
# flight panel, the lights, the MF-RF switch and the pilot's controls, served on 127.0.0.1 by `tifs cockpit`
# (`tifs rig --cockpit`). Read by tifs_vss/stations/cockpit/settings.py; every value with unit, range and origin.

server:
  port: {value: 8642, min: 1024, max: 65535, source: "design", description: "[port] http://127.0.0.1:<port>/ (loopback only)"}
  display_rate: {value: 50, unit: Hz, min: 30, max: 120, source: "design: the panel is drawn at 30 Hz or better",
                 description: "the server sends the instruments this often; the page draws every animation frame"}
  page_timeout: {value: 300, unit: s, min: 1, max: 86400, source: "design",
                 description: "tifs rig --cockpit waits this long for the page before engaging (the evaluation pilot takes the seat)"}

# MF-RF patch panel: "These instruments can be connected through the MF-RF patch panel to present data either
# from the TIFS sensors directly or that from the computed model being evaluated" (Section VIII).
instruments: {value: model, description: "model or tifs: what the instruments show at start (the switch on the page changes it)"}

# Pilot forces: full-scale forces are the Table 7.1 maximum forces of the feel system (config/feel.yaml).
gamepad:
  # The Gamepad API's standard mapping: axis 0/1 left stick x/y (y + down, i.e. stick aft), 2/3 right stick.
  # sign: +1 or -1 from the axis to the force's positive direction (column + aft, wheel + clockwise, pedals +
  # right pedal forward). axis -1: no such axis on this controller.
  column: {axis: {value: 1, min: -1, max: 31, description: "[index] stick fore-aft"}, sign: {value: 1, min: -1, max: 1, description: "[1] axis + (stick aft) is a pull"}}
  wheel:  {axis: {value: 0, min: -1, max: 31, description: "[index] stick left-right"}, sign: {value: 1, min: -1, max: 1, description: "[1] axis + (stick right) is clockwise"}}
  pedals: {axis: {value: 2, min: -1, max: 31, description: "[index] twist or right stick x"}, sign: {value: 1, min: -1, max: 1, description: "[1] axis + is right pedal forward"}}
  deadzone: {value: 0.05, unit: "1", min: 0.0, max: 0.5, source: "design", description: "fraction of an axis' travel read as zero"}

keyboard:
  # held keys: W/S or Up/Down column push/pull, A/D or Left/Right wheel, Q/E pedals; the force ramps up while
  # held and back to zero on release (a pilot's hand, not a switch)
  column_force: {value: 20, unit: lb, min: 0, max: 100, source: "design (Table 7.1: 100 lb maximum)", description: "column force of a held key"}
  wheel_force: {value: 10, unit: lb, min: 0, max: 100, source: "design (Table 7.1: 100 lb maximum)", description: "wheel force of a held key"}
  pedal_force: {value: 40, unit: lb, min: 0, max: 200, source: "design (Table 7.1: 200 lb maximum)", description: "pedal force of a held key"}
  ramp_time: {value: 0.3, unit: s, min: 0, max: 5, source: "design", description: "time for a held key's force to build up (and to fall on release)"}

mouse:
  # drag in the control box: x is the wheel, y the column (down: pull), at full scale at the box's edge
  full_scale: {value: 0.5, unit: "1", min: 0.05, max: 1.0, source: "design", description: "fraction of the Table 7.1 maximum force at the edge of the box"}

flight_director:
  # Steering needles of the ADI. The report's flight director computer is not modelled; the needles steer to
  # the attitude held at engagement (wings level, the engage pitch attitude): an assumption, docs/cockpit.md.
  pitch_full_scale: {value: 5.0, unit: deg, min: 0.5, max: 30, source: "assumed", description: "pitch error at full deflection of the horizontal needle"}
  roll_full_scale: {value: 15.0, unit: deg, min: 1, max: 90, source: "assumed", description: "bank error at full deflection of the vertical needle"}

lights:
  ground_elevation: {value: 0.0, unit: ft, min: -1500, max: 15000, source: "assumed: a sea-level field",
                     description: "height of the simulated ground: radar altitude, touchdown light"}
  touchdown_height: {value: 0.0, unit: ft, min: 0, max: 50, source: "Section VIII: 'a touchdown light to indicate a simulated touchdown'",
                     description: "radar altitude at or below which the touchdown light comes on"}
  # marker beacons along the run's north axis from its origin: "a marker beacon light to indicate passage over a
  # marker beacon" (Section VIII); the light is on inside the beacon's cone (half-angle below)
  markers:
    north: {value: [], unit: m, description: "north positions of the beacons"}
    cone_half_angle: {value: 40, unit: deg, min: 1, max: 89, source: "assumed (a fan marker's beam)", description: "half-angle of a beacon's cone"}
