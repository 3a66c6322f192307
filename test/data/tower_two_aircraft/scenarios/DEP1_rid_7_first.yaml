# DEP1_rid_7_first: made by test/data/make_bags.py (drone-risk assess this file)
aircraft:
  start: [0.0, 0.0, 0.0]
  phases:
  - {duration: 30.0, speed: 0.0, acceleration: 2.0343333333333335, heading: 45.0,
    climb: 0.0}
  - {duration: 3.3, speed: 61.03, acceleration: 1.471, heading: 45.0, climb: 10.0}
  - {duration: 19.0, speed: 65.98, acceleration: 0.0, heading: 45.0, climb: 10.0}
  - {duration: 10.0, speed: 65.98, acceleration: 2.942, heading: 45.0, climb: 0.0}
  - {duration: 37.6, speed: 95.98, acceleration: 0.0, heading: 45.0, climb: 7.0}
drone:
  sightings:
  - t: -39.0
    position: [1767.766953, -353.553391, 150.0]
    covariance:
    - [9.0, 0.0, 0.0]
    - [0.0, 9.0, 0.0]
    - [0.0, 0.0, 16.0]
