# Paper Fig. 15(a), collision-zone radius sweep (Sec. 4.3): radius r = 600 m, height h = 300 m.
#
# Paper: drone at X_D (1000, 1500, 500) m at liftoff, collision angles (-56.8102 deg,
# -52.4102 deg), radii 200, 300, 450 and 600 m at h = 300 m; "the collision probability
# increases as the collision zone goes bigger".
#
# Assumed here: the default take-off of config/default_scenario.yaml and the default drone
# sighting covariance; collision-course planning with the Mavic 2's climb/descent limits
# (the paper ignores them), see docs/paper-reproduction.md.  The planned courses do not
# depend on r or h (the tolerance L spans the minimum zone r_min of paper Fig. 4).
collision_zone: {radius: 600.0, height: 300.0}
drone:
  sightings:
    - {t: 0.0, position: [1000.0, 1500.0, 500.0]}
