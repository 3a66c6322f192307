# Paper Fig. 12 and Fig. 13, drone trajectory 1 of three (Sec. 4.2): a known trajectory.
#
# Paper: drone at X_D (1800, 1500, 500) m; along trajectory 1 it "takes 23.3 s ... to arrive
# at the position X_3 on CA's trajectory", which "the CA takes 35.0 s" to pass: the two are
# staggered in time and "more likely to avoid" each other.
#
# Assumed here: X_3 = X_CA(35.0) on our CA path (default take-off of
# config/default_scenario.yaml) = (1771.243, 1771.243, 285.634) m; the drone flies straight
# there in 23.3 s:
#   v = (X_3 - X_D) / 23.3 s = (-1.2342, 11.6413, -9.2002) m/s, |v| = 14.89 m/s
# (the 9.2 m/s descent exceeds the Mavic 2's 3 m/s; a given path is taken as it is), then
# levels off with the same horizontal velocity (the straight line would hit the ground at
# 54.3 s).
# Zone r = 500 m, h = 300 m (defaults; the paper does not state the zone of Fig. 13).
drone:
  sightings:
    - {t: 0.0, position: [1800.0, 1500.0, 500.0]}
  trajectory:
    - {t: 0.0, velocity: [-1.234194, 11.641342, -9.200249]}
    - {t: 23.3, velocity: [-1.234194, 11.641342, 0.0]}
