"""
Collision-course planning (paper Eq. 1-2): the planner, its roots and the tolerance pieces.

The earliest intercept per tolerance, the envelope and closest-approach fallbacks, and the
split of [0, r_min] into the pieces on which a course keeps its regime.
"""
