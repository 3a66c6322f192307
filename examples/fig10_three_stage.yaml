# Paper Fig. 10 and Fig. 11, the three-stage drone trajectory (Sec. 4.2).
#
# Paper: stages 1st-34th s, 34th-43rd s and 43rd-70th s; "the drone over the take-off
# trajectory of a CA firstly approaches the CA and then turns for a short time interval
# before gradually leaving the CA"; the probability is larger where the relative distance
# is smaller.  The paper gives neither the start position nor the velocities.
#
# Assumed here: the start of Fig. 8, X_D (1353.9, 1253.9, 497.2) m, and three straight legs
# (piecewise-constant velocity, paper Eq. 11):
#   0-34 s  approach: (13.4, 10.1, -3.0) m/s (17.0 m/s, 3 m/s descent) to (1809.5, 1597.3,
#           395.2) m, 150 m beside and 121 m above the CA, which passes at t = 34 s;
#   34-43 s turn: level flight along the CA's heading, (14.14, 14.14, 0) m/s (20 m/s);
#   43-70 s leave: away from the CA's track, climbing, (12, -15, 5) m/s (19.8 m/s).
# CA: the default take-off of config/default_scenario.yaml; zone r = 500 m, h = 300 m.
drone:
  sightings:
    - {t: 0.0, position: [1353.9, 1253.9, 497.2]}
  trajectory:
    - {t: 0.0, velocity: [13.4, 10.1, -3.0]}
    - {t: 34.0, velocity: [14.14, 14.14, 0.0]}
    - {t: 43.0, velocity: [12.0, -15.0, 5.0]}
