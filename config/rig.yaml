# The one description of the hardware-in-the-loop rig. `tifs rig` runs it, launch/rig.launch.py is
# generated from it (`tifs rig --write-launch`) and docs/graph.md draws it (`tifs rig --write-graph`), so the
# three cannot drift; test/test_rig.py checks that the generated files are in sync.
#
# Nodes are configured in this order and then activated in this order; the frame master (the airframe) comes
# last, so every subscriber exists before the first frame is published. Which nodes share an OS process is the
# layout's (below): a node alone runs the executable `ros2 run tifs_vss <executable>` runs; several nodes run in
# one `vss_container` process, on one executor, each still its own node (name, parameters, lifecycle, topics,
# diagnostics).
package: tifs_vss
default_scenario: elevator_step
clock: lockstep                 # lockstep | realtime (tifs rig --clock)
parameters_file: nodes.yaml     # config/nodes.yaml, the `node_name: ros__parameters:` file every node gets

nodes:
  - {name: safety_trip, executable: safety_trip}
  - {name: servo_emulator, executable: servo_emulator, role: servos}
  - {name: model_following, executable: model_following}
  - name: model_computer
    executable: model_computer
    patches: {model_gust_source: /model/gust_input}   # the gust patch: measured, canned or none (scenario)
  - {name: gust_estimator, executable: gust_estimator}
  - {name: feel_system, executable: feel_system}
  - {name: pilot_source, executable: pilot_source}
  - {name: airframe, executable: airframe, frame_master: true}

# Processes (composition). `tifs rig --layout <name>`; `separate` (every node a process of its own) is always
# there. The safety trip and the servo emulation keep processes of their own in every layout: the fail-safe chain
# must not share a fate with what it watches (a killed or frozen process takes every node it hosts with it).
layouts:
  composed:                     # the frame chain in one process (docs/performance.md: what it bought)
    vss: [airframe, pilot_source, feel_system, gust_estimator, model_computer, model_following]
    safety_trip: [safety_trip]
    servo_emulator: [servo_emulator]
layout: composed                # the default layout

# Real-time scheduling of `tifs rig --clock realtime` (never in lockstep: a FIFO process that is always busy would
# take a core from everything else). Applied where the user may (root, CAP_SYS_NICE, an rtprio limit); where not,
# the rig says in one line what is missing and flies at normal priority. SCHED_FIFO priorities [1, 99], or 0 for
# normal scheduling at the `nice` below: a process runs at the highest of its nodes'; the frame master's deadline
# loop runs on its own thread at frame_master. The recorder and the rig's monitor are not SCHED_FIFO: with them
# the FIFO processes kept a core busy for most of a second, and the kernel's fair server (Linux 6.12 and later:
# normal tasks get 50 ms of every second on a CPU that real-time tasks hold) then stopped the frame master for
# 48 to 52 ms about once a second, five frames at 100 Hz (docs/performance.md). At nice -10 they still outweigh
# any normal process nine to one, and lose nothing.
realtime:
  scheduling: {value: fifo, description: "fifo (SCHED_FIFO, as chrt -f) or none"}
  lock_memory: {value: true, description: "mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) in every process: no page faults in a frame"}
  priorities:
    frame_master: {value: 60, unit: "1", min: 1, max: 99, description: "the airframe's deadline loop: the graph's clock, above all"}
    servos: {value: 58, unit: "1", min: 1, max: 99, description: "servo emulation, servo-box bridge and box: the fail-safe's end"}
    safety_trip: {value: 56, unit: "1", min: 1, max: 99, description: "the safety trip: runs before the chain it watches"}
    nodes: {value: 50, unit: "1", min: 1, max: 99, description: "every other node's process (the frame chain)"}
    recorder: {value: 0, unit: "1", min: 0, max: 99, description: "0: normal scheduling at nice.recorder, below the chain"}
    monitor: {value: 0, unit: "1", min: 0, max: 99, description: "the rig's own process (its monitor and client); 0: normal scheduling at nice.monitor"}
  nice:
    recorder: {value: -10, unit: "1", min: -20, max: 19, description: "nice of the recorder at normal scheduling: nine times the weight of a nice-0 process"}
    monitor: {value: -5, unit: "1", min: -20, max: 19, description: "nice of the rig's own process at normal scheduling"}

record:
  enabled: true
  topics: all                   # every patch-panel topic (config/patch_panel.yaml)
  directory: out/rig            # runs go to out/rig/<scenario>_<clock>_<time>/ (bags/ holds curated samples)

timeouts:
  start: {value: 40.0, unit: s, min: 1.0, max: 600.0, description: "until every node answers its lifecycle services"}
  transition: {value: 60.0, unit: s, min: 1.0, max: 600.0, description: "one configure or activate (a configure that trims or synthesizes gains loads scipy.optimize then)"}
  healthy: {value: 40.0, unit: s, min: 1.0, max: 600.0, description: "until every node has computed frame 0"}
  frame_progress: {value: 10.0, unit: s, min: 0.5, max: 600.0, description: "no new frame for this long: the rig trips"}
  stop: {value: 15.0, unit: s, min: 1.0, max: 600.0, description: "for the nodes to exit after SIGINT"}
