# The node parameters of this bag (made by test/data/make_bags.py); make demo lays
# them over config/drone_risk_node.yaml.
/**/drone_risk:
  ros__parameters:
    origin: [51.47, -0.4543, 25.0]
