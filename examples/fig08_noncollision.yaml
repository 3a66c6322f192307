# Paper Fig. 8(b) and Fig. 9, "non-collision" case (Sec. 4.2): a known drone trajectory.
#
# Paper: same start X_D (1353.9, 1253.9, 497.2) m as the collision case, a different drone
# velocity; "the level of the collision risk is relatively lower by comparing it with the
# collision case".  The paper gives no number for the velocity.
#
# Assumed here: the same horizontal velocity as fig08_collision.yaml (so the drone crosses
# the same ground point at t = 35 s), but climbing at the Mavic 2's maximum 5 m/s instead of
# descending: v = (11.9241, 14.7812, 5.0) m/s, |v| = 19.64 m/s.  At t = 35 s the drone is
# then about 384 m straight above the CA (the zone's half height is 150 m).
# CA: the default take-off of config/default_scenario.yaml; zone r = 500 m, h = 300 m.
drone:
  sightings:
    - {t: 0.0, position: [1353.9, 1253.9, 497.2]}
  trajectory:
    - {t: 0.0, velocity: [11.924094, 14.781237, 5.0]}
