"""drone_risk_ros: collision probability of an intruding drone against a commercial aircraft."""

__version__ = '0.1.0'
