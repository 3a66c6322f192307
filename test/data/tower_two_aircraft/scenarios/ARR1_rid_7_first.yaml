# ARR1_rid_7_first: made by test/data/make_bags.py (drone-risk assess this file)
aircraft:
  start: [-6366.646641, -4366.646641, 397.753267]
  phases:
  - {duration: 100.0, speed: 80.0, acceleration: -0.08, heading: 45.0, climb: -3.0}
  - {duration: 25.0, speed: 72.0, acceleration: -2.4, heading: 45.0, climb: 0.0}
drone:
  sightings:
  - t: 1.0
    position: [1767.766953, -353.553391, 150.0]
    covariance:
    - [9.0, 0.0, 0.0]
    - [0.0, 9.0, 0.0]
    - [0.0, 0.0, 16.0]
