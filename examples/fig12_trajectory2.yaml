# Paper Fig. 12 and Fig. 13, drone trajectory 2 of three (Sec. 4.2): a known trajectory.
#
# Paper: drone at X_D (1800, 1500, 500) m; along trajectory 2 "there exists t_CA = t_D =
# 27.4 s": drone and CA reach X_1 at the same time, a high collision probability.
#
# Assumed here: X_1 = X_CA(27.4) on our CA path (default take-off of
# config/default_scenario.yaml) = (1283.795, 1283.795, 254.052) m; the drone flies straight
# there in 27.4 s:
#   v = (X_1 - X_D) / 27.4 s = (-18.8396, -7.8907, -8.9762) m/s, |v| = 22.31 m/s,
# then levels off with the same horizontal velocity (the straight line would hit the
# ground at 55.7 s).  On our CA path no 20 m/s course from X_D meets the CA at 27.4 s: this
# drone is 12 % faster than the Mavic 2's 20 m/s and descends 3x faster than its 3 m/s (a
# given path is taken as it is).  Zone r = 500 m, h = 300 m (defaults).
drone:
  sightings:
    - {t: 0.0, position: [1800.0, 1500.0, 500.0]}
  trajectory:
    - {t: 0.0, velocity: [-18.83959, -7.890685, -8.976195]}
    - {t: 27.4, velocity: [-18.83959, -7.890685, 0.0]}
