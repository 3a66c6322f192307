# Paper Fig. 14(a), one position update "far away" from the CA's trajectory (Sec. 4.3):
# collision-course planning (no known trajectory), re-planned at the update.
#
# Paper: X_D1 (1800, 1500, 500) m at liftoff, update X_D2 (2120, 2188, 105.7) m at 22.5 s;
# "the collision angles change from (-80.8048 deg, -80.3028 deg) to (-82.2157 deg,
# -81.8759 deg)".
#
# Assumed here: the default take-off of config/default_scenario.yaml (the paper gives no
# heading or climb angles), the drone's default sighting covariance (5 m horizontal, 3 m
# vertical, 1 sigma) for both fixes, zone r = 500 m, h = 300 m.  Unlike the paper, the
# planner respects the Mavic 2's 5 m/s climb and 3 m/s descent limits, so the courses
# here are 'envelope' / 'closest_approach' intercepts (see docs/paper-reproduction.md,
# which also shows the paper's unlimited collision courses).
drone:
  sightings:
    - {t: 0.0, position: [1800.0, 1500.0, 500.0]}
    - {t: 22.5, position: [2120.0, 2188.0, 105.7]}
