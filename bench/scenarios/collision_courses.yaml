# An encounter whose whole course family is straight collision courses (no climb or
# descent limit binds): a DJI Mavic 2 sighted 20 s before liftoff, 500 m to the side of
# the default take-off's ground track and 350 m up.  Every tolerance L in [0, r_min] has
# a course that meets the CA within L at 20 m/s, descending at 1.7-1.8 m/s (within the
# Mavic's 3 m/s).  Used by bench/bench_assess.py as the all-collision-course case.
drone:
  sightings:
    - {t: -20.0, position: [2600.0, 1900.0, 350.0]}
