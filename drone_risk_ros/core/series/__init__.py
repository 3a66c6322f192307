"""
The time series: an encounter's cases, the mean over the tolerance, assessments, Monte-Carlo.

``assessment`` is the entry point (``assess``, ``Assessor``); ``combined_risk`` combines the
series of several drones; ``monte_carlo`` simulates the same stochastic model.
"""
