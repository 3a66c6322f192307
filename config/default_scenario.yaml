# Default scenario of drone_risk_ros: an A320 taking off, a DJI Mavic 2 intruder.
# Every key that a scenario file leaves out takes its value from here (SI units, degrees).
# Sources: Zhang, Liu, Ng, Low, Transp. Res. Part C 2020 ("the paper"), Tables 1-2, Sec. 4.
#
# Assumptions of ours, where the paper gives no number:
# - Geometry of the take-off (heading, climb angles): the paper gives none. We fly along
#   heading 45 deg (the diagonal its figures show) with flight-path angles 10, 10, 0, 7 deg
#   (phase 3 of Table 2 is "horizontally accelerating": level).
# - Table 2's start speeds are used as given; they do not quite follow from its
#   accelerations (61.03 + 0.15 g * 3.3 = 65.88, table 65.98; 65.98 + 0.3 g * 10 = 95.40,
#   table 95.98), so the speed steps by 0.10 and 0.58 m/s at those phase boundaries.
#   g = 9.80665 m/s^2: 0.15 g = 1.471, 0.3 g = 2.942 m/s^2.
# - CA uncertainty: the paper's growth rates g_a^2 = 7.72, g_c^2 = 13.58, g_v^2 = 8.93 carry
#   no units.  We read g_a^2 and g_v^2 in m^2/s^2 (g_a = 2.78 m/s, g_v = 2.99 m/s) and
#   g_c^2 in m^2/km^2 (g_c = 3.685 m per km flown = 0.003685 m/m), with the cross-track
#   error capped at 100 m (a value the paper leaves open; Paielli & Erzberger's order).
# - Drone uncertainty: the paper's Fig. 5 gives measured variances of the Mavic 2 without a
#   table of numbers; we take Brownian diffusion 4, 4, 1 m^2/s (sigma 2 m after 1 s, 17 m
#   along track after 70 s) and a sighting covariance of 5 m horizontal, 3 m vertical (1 sigma).
# - Collision zone: r = 500 m, h = 300 m, the paper's Fig. 14/15 base case.
# - Minimum collision zone (paper Fig. 4): r_min = (max(CA length, wingspan)
#   + max(drone length, width)) / 2 = 18.95 m; the tolerance L is sampled over [0, r_min].
time_step: 0.1                 # s between output samples
horizon: null                  # s after liftoff; null: end of the flight plan (69.9 s)
collision_zone: {radius: 500.0, height: 300.0}
aircraft:
  start: [0.0, 0.0, 0.0]
  phases:                      # paper Table 2 + our geometry
    - {duration: 3.3, speed: 61.03, acceleration: 1.471, heading: 45.0, climb: 10.0}
    - {duration: 19.0, speed: 65.98, acceleration: 0.0, heading: 45.0, climb: 10.0}
    - {duration: 10.0, speed: 65.98, acceleration: 2.942, heading: 45.0, climb: 0.0}
    - {duration: 37.6, speed: 95.98, acceleration: 0.0, heading: 45.0, climb: 7.0}
  initial_covariance: [[0, 0, 0], [0, 0, 0], [0, 0, 0]]
  uncertainty: {model: paielli_erzberger, along_rate: 2.78, cross_rate: 0.003685,
                cross_max: 100.0, vertical_rate: 2.99}
  dimensions: {length: 37.57, wingspan: 34.09, height: 11.76}   # A320, Table 1
drone:                         # DJI Mavic 2, Table 1
  speed: 20.0                  # max speed (S-mode)
  max_climb_rate: 5.0
  max_descent_rate: 3.0
  dimensions: {length: 0.322, width: 0.242, height: 0.084}
  uncertainty: {model: brownian, diffusion: [4.0, 4.0, 1.0]}
  sighting_covariance: [[25, 0, 0], [0, 25, 0], [0, 0, 9]]   # for sightings that give none
  sightings:
    - {t: 0.0, position: [1800.0, 1500.0, 500.0]}
planning:
  method: quadrature           # integrate over the tolerance L; paper: the plain mean (Eq. 19)
  epsilon: 0.001               # convergence of the course family (paper Eq. 20)
  max_trajectories: 256        # the cap on the number of courses, for either method
# The restricted-area map (`drone-risk map`): every grid point at every level is a cell, the
# peak collision probability of a drone sighted there, the worst over the sighting times.
map:
  x: [-3000.0, 8000.0]         # m, first and last grid point in the scenario frame
  y: [-4000.0, 4000.0]
  step: 100.0                  # m between grid points
  levels: [15.0, 30.0, 60.0, 90.0, 120.0]   # m, drone altitudes (about 50 .. 400 ft)
  sighting_times: [0.0]        # s since liftoff (negative: before it); the worst is kept
  threshold: null              # the boundary's probability; null: the alert threshold, 0.01
# Where the scenario frame lies. x east, y north, z up: the local east-north-up frame at the
# origin; a phase's heading is counted from east towards north (compass bearing = 90 deg -
# heading). With latitude and longitude, every map output is also in WGS84.
airport:
  latitude: null               # deg (WGS84) of the frame's origin; null: local frame only
  longitude: null
  elevation: 0.0               # m above the WGS84 ellipsoid of the origin
  runway: [[-1414.21, -1414.21], [707.11, 707.11]]   # its two ends (m): 3 km, lift-off 1 km
                                                     # before the far end, heading 45 deg
