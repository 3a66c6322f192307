# ARR1_drone_a_last: made by test/data/make_bags.py (drone-risk assess this file)
aircraft:
  start: [-6366.646641, -4366.646641, 397.753267]
  phases:
  - {duration: 100.0, speed: 80.0, acceleration: -0.08, heading: 45.0, climb: -3.0}
  - {duration: 25.0, speed: 72.0, acceleration: -2.4, heading: 45.0, climb: 0.0}
drone:
  sightings:
  - t: 42.0
    position: [-4255.519621, -530.179074, 120.0]
