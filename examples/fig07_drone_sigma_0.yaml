# Paper Fig. 6 and Fig. 7, sensitivity to the drone's error (Sec. 4.1):
# zero drone error (no sighting error, no diffusion).
#
# Paper: drone at X_D (1500, 1000, 500) m; drone standard deviation "zero, basic value
# (taken from Fig. 5), 1.5 times, and 6.0 times of basic value"; "in the case of zero
# position error, the collision probability is highest" and it "becomes lower in pace with
# the increase of standard deviation of relative position error".  CA error growth g_a^2 =
# 7.72, g_c^2 = 13.58, g_v^2 = 8.93 (config/default_scenario.yaml says how we read them).
#
# Assumed here: the paper's Fig. 5 gives no table of numbers; our basic drone error is the
# default Brownian diffusion (4, 4, 1) m^2/s (along, cross, vertical) plus a sighting
# covariance of 5 m horizontal, 3 m vertical (1 sigma).  Scaling the standard deviation by
# k = 0 scales both the diffusion and the sighting covariance by k^2 = 0.  Default
# take-off, zone r = 500 m, h = 300 m, planning with the Mavic 2's climb/descent limits.
drone:
  uncertainty: {model: brownian, diffusion: [0.0, 0.0, 0.0]}
  sighting_covariance: [[0.0, 0, 0], [0, 0.0, 0], [0, 0, 0.0]]
  sightings:
    - {t: 0.0, position: [1500.0, 1000.0, 500.0]}
