"""
The collision probability of one case: P = P_H * P_V over the CA's cylinder.

P_V in closed form (``cylinder``); P_H, a 2-D Gaussian's mass in a disc (``disc``), by
Gauss-Hermite or Gauss-Legendre panels along the ellipse's minor axis, with its geometry in
double-double arithmetic, or in closed form for an isotropic covariance (``isotropic``).
"""
