# Paper Fig. 14(c), two position updates (Sec. 4.3): collision-course planning,
# re-planned at each update.
#
# Paper: updates at 22.5 s and 32 s; "the drone's initial position and the next two updated
# positions are X_D1 (800, 1500, 500), X_D2 (2120, 2188, 105.7) and X_D3 (2908.2, 2953.2,
# 248.3)"; angle ranges in turn (16.3225, 18.0423), (15.8162, 17.0627) and (-76.7505,
# -76.1448) deg.
#
# Assumed here: X_D1 = (1800, 1500, 500) m, taking "800" for a typo of 1800 (the initial
# position of Figs. 14(a), (b) and X_D2 are the same as in 14(a)).  Note that the paper's
# own numbers do not settle this: its first angle range here differs from 14(a)'s
# (-80.8048, -80.3028), which hints that another X_D1 was used, and its second range
# differs from 14(a)'s for the same X_D2 at the same time, which no X_D1 can explain.
# Default take-off of config/default_scenario.yaml, default sighting covariance, zone
# r = 500 m, h = 300 m; the planner respects the Mavic 2's climb/descent limits.
drone:
  sightings:
    - {t: 0.0, position: [1800.0, 1500.0, 500.0]}
    - {t: 22.5, position: [2120.0, 2188.0, 105.7]}
    - {t: 32.0, position: [2908.2, 2953.2, 248.3]}
