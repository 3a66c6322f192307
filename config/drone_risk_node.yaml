# Parameters of drone_risk_node (docs/node.md, "Parameters").
#   ros2 run drone_risk_ros drone_risk_node --ros-args --params-file config/drone_risk_node.yaml
#   drone_risk_node --ros-args --params-file config/drone_risk_node.yaml      (pip install)
#
# Every model setting comes from the scenario file (`scenario`, '' = the packaged
# config/default_scenario.yaml); a model parameter given here overrides the scenario key of
# the same dotted name (e.g. collision_zone.radius). Omit a key to keep the scenario's
# value. Doubles need a decimal point (500.0, not 500): ROS parameters are strictly typed.
# The key /**/drone_risk matches the node in any namespace.
#
# Departure: with these defaults the node waits for the departing aircraft's flight plan on
# flight_plan (nav_msgs/Path) or flight_plan_phases (trajectory_msgs/MultiDOFJointTrajectory),
# keeping the fixes that arrive meanwhile, and /diagnostics says so (WARN). To fly the
# scenario's own take-off instead, set liftoff_time to its ROS time in s, e.g.
#   -p liftoff_time:=1767225600.0
/**/drone_risk:
  ros__parameters:
    scenario: ''                     # scenario YAML (README); its sightings are ignored
    frame_id: map                    # frame of fixes, flight plans and outputs
    liftoff_time: -1.0               # ROS time (s) of liftoff of the scenario's plan; < 0: none
    track_timeout: 30.0              # s (node clock) without a fix before a track is dropped
    max_tracks: 32                   # live tracks at most; new ids are refused beyond
    alert:
      on_threshold: 0.01             # alert on when the peak probability reaches this
      off_threshold: 0.005           # ... and off when it falls below this (hysteresis)
    input:
      max_future: 1.0                # s: refuse fixes stamped further ahead of the clock
      stale_after: 5.0               # s: refuse older fixes; diagnostics warn about stale tracks
      max_abs_coordinate: 100000.0   # m: refuse positions beyond this in any coordinate
      max_origin_distance: 50000.0   # m: refuse WGS84 fixes farther from the origin
    # origin: [51.47, -0.4543, 25.0] # lat, lon (deg), altitude above the ellipsoid (m) of the
    #                                # frame's origin (ENU); unset: tracks_wgs84 is refused
    diagnostics_period: 1.0          # s (node clock) between /diagnostics and timeout checks
    # Model overrides, for example:
    # time_step: 0.1
    # horizon: 0.0                   # 0: end of the flight plan
    # collision_zone: {radius: 500.0, height: 300.0}
    # drone: {speed: 20.0}
    # planning: {epsilon: 0.001, max_trajectories: 256}
