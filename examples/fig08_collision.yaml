# Paper Fig. 8(a) and Fig. 9, "collision" case (Sec. 4.2): a known drone trajectory.
#
# Paper: drone at X_D (1353.9, 1253.9, 497.2) m, CA at (0, 0, 0) at liftoff; "the collision
# happens at the 35th second with the minimal mean relative distance and the largest
# collision probability correspondingly appears at the same time".
#
# Assumed here (the paper gives no velocity and no CA geometry): the CA flies the default
# take-off of config/default_scenario.yaml (heading 45 deg, climb 10/10/0/7 deg).  The drone
# flies one straight leg that meets the CA's nominal position at t = 35 s:
#   X_CA(35) = (1771.243, 1771.243, 285.634) m  (core FlightPlan.position(35.0)),
#   v = (X_CA(35) - X_D) / 35 s = (11.9241, 14.7812, -6.0447) m/s, |v| = 19.93 m/s.
# The speed is within the Mavic 2's 20 m/s, but the 6.04 m/s descent exceeds its 3 m/s
# limit: a given path is taken as it is (the paper ignores the vertical limits too).
# Collision zone: the defaults r = 500 m, h = 300 m (the paper does not say which zone it
# used for Figs. 8-13).
drone:
  sightings:
    - {t: 0.0, position: [1353.9, 1253.9, 497.2]}
  trajectory:
    - {t: 0.0, velocity: [11.924094, 14.781237, -6.044737]}
