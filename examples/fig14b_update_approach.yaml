# Paper Fig. 14(b), one position update that "approaches" the CA's trajectory (Sec. 4.3):
# collision-course planning, re-planned at the update.
#
# Paper: X_D1 (1800, 1500, 500) m at liftoff, update X_D2 (1126, 1133, 101.6) m at 22.5 s;
# "the collision angles change from (-80.8048 deg, -80.3028 deg) to (-37.1760 deg,
# -30.3898 deg)".
#
# Assumed here: the default take-off of config/default_scenario.yaml, default sighting
# covariance, zone r = 500 m, h = 300 m; the planner respects the Mavic 2's climb/descent
# limits (the paper does not), see docs/paper-reproduction.md.
drone:
  sightings:
    - {t: 0.0, position: [1800.0, 1500.0, 500.0]}
    - {t: 22.5, position: [1126.0, 1133.0, 101.6]}
