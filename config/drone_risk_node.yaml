# Parameters of drone_risk_node (DESIGN 3.2).
#   ros2 run drone_risk_ros drone_risk_node --ros-args --params-file config/drone_risk_node.yaml
#   drone_risk_node --ros-args --params-file config/drone_risk_node.yaml      (pip install)
#
# Every model setting comes from the scenario file (`scenario`, '' = the packaged
# config/default_scenario.yaml); a model parameter given here overrides the scenario key of
# the same dotted name (e.g. collision_zone.radius). Omit a key to keep the scenario's
# value. Doubles need a decimal point (500.0, not 500): ROS parameters are strictly typed.
# The key /**/drone_risk matches the node in any namespace.
/**/drone_risk:
  ros__parameters:
    scenario: ''                     # scenario YAML (DESIGN 3.1); its sightings are ignored
    frame_id: map                    # frame of sightings, flight plans and outputs
    default_flight_plan: true        # use the scenario's flight plan until a Path arrives
    liftoff_time: 0.0                # ROS time (s) of liftoff for the default flight plan
    alert:
      on_threshold: 0.01             # alert on when the peak probability reaches this
      off_threshold: 0.005           # ... and off when it falls below this (hysteresis)
    input:
      max_future: 1.0                # s: refuse sightings stamped further ahead of the clock
      stale_after: 5.0               # s: refuse older sightings; diagnostics warn when stale
      max_abs_coordinate: 100000.0   # m: refuse positions beyond this in any coordinate
    diagnostics_period: 1.0          # s (node clock) between /diagnostics messages
    # Model overrides, for example:
    # time_step: 0.1
    # horizon: 0.0                   # 0: end of the flight plan
    # collision_zone: {radius: 500.0, height: 300.0}
    # drone: {speed: 20.0}
    # planning: {epsilon: 0.001, max_trajectories: 256}
