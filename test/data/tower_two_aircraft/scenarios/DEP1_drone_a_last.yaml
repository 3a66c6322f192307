# DEP1_drone_a_last: made by test/data/make_bags.py (drone-risk assess this file)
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
  - t: 2.0
    position: [-4255.519621, -530.179074, 120.0]
