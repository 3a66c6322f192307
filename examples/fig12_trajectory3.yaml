# Paper Fig. 12 and Fig. 13, drone trajectory 3 of three (Sec. 4.2): a known trajectory.
#
# Paper: drone at X_D (1800, 1500, 500) m; along trajectory 3 it "takes ... 56.0 s ... to
# arrive at the position X_2 on CA's trajectory", which "the CA takes ... 20.0 s" to pass:
# the drone comes 36 s late.
#
# Assumed here: X_2 = X_CA(20.0) on our CA path (default take-off of
# config/default_scenario.yaml) = (913.125, 913.125, 227.700) m; the drone flies straight
# there in 56.0 s:
#   v = (X_2 - X_D) / 56 s = (-15.8371, -10.4799, -4.8625) m/s, |v| = 19.60 m/s
# (the 4.9 m/s descent exceeds the Mavic 2's 3 m/s), then levels off with the same
# horizontal velocity, like trajectories 1 and 2.  Zone r = 500 m, h = 300 m (defaults).
drone:
  sightings:
    - {t: 0.0, position: [1800.0, 1500.0, 500.0]}
  trajectory:
    - {t: 0.0, velocity: [-15.837058, -10.479915, -4.862492]}
    - {t: 56.0, velocity: [-15.837058, -10.479915, 0.0]}
