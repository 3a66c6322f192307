"""
Independent references the tests and the benchmarks check the core against.

``reference(mean, cov, radius)``: P(|X| < radius) for X ~ N(mean, cov) in 2-D, to 30 digits
with mpmath (the float inputs taken exactly), by a quadrature of its own: not the core's
Gauss-Hermite rules or panels. Neither part of the package nor of the tests, so that
test/ and bench/ both use it without depending on each other.
"""

_CUT = 12            # |normal argument| beyond which Phi is 0 or 1 to 1e-33


def phi(x):
    """Return the normal CDF in mpmath (erfc: exact in the lower tail, quicker than ncdf)."""
    import mpmath as mp
    return mp.erfc(-x / mp.sqrt(2)) / 2


def _phi_diff(u, v):
    """Phi(u) - Phi(v) (u >= v) in mpmath, the far tails short-circuited."""
    import mpmath as mp
    if u < -_CUT or v > _CUT:
        return mp.mpf(0)
    pu = mp.mpf(1) if u > _CUT else phi(u)
    pv = mp.mpf(0) if v < -_CUT else phi(v)
    return pu - pv


def reference(mean, cov, radius):
    """
    P(|X| < radius), X ~ N(mean, cov), to 30 digits (the float inputs taken exactly).

    P = integral over x of phi1(x) [Phi((h(x) - m2)/s2) - Phi((-h(x) - m2)/s2)], x the major
    axis, h the half chord, with x = r sin(psi) and breakpoints at the ends of the 12-sigma
    window, at the mean and where the inner argument crosses 0.
    """
    import mpmath as mp
    with mp.workdps(30):
        mx, my = (mp.mpf(float(v)) for v in mean)
        a = mp.mpf(float(cov[0][0]))
        c = mp.mpf(float(cov[1][1]))
        b = (mp.mpf(float(cov[0][1])) + mp.mpf(float(cov[1][0]))) / 2
        r = mp.mpf(float(radius))
        if r == 0:
            return mp.mpf(0)
        l1 = (a + c) / 2 + mp.sqrt(((a - c) / 2) ** 2 + b * b)
        if l1 == 0:
            return mp.mpf(1) if mx * mx + my * my < r * r else mp.mpf(0)
        l2 = (a * c - b * b) / l1
        v = (l1 - c, b) if a >= c else (b, l1 - a)          # major eigenvector
        nv = mp.sqrt(v[0] ** 2 + v[1] ** 2)
        u1 = (v[0] / nv, v[1] / nv) if nv > 0 else (mp.mpf(1), mp.mpf(0))
        m1 = mx * u1[0] + my * u1[1]
        m2 = abs(my * u1[0] - mx * u1[1])
        s1 = mp.sqrt(l1)
        if l2 <= 0:                                         # the line y = m2
            if m2 >= r:
                return mp.mpf(0)
            h = mp.sqrt(r * r - m2 * m2)
            return _phi_diff((h - m1) / s1, (-h - m1) / s1)
        s2 = mp.sqrt(l2)
        k = 1 / (s1 * mp.sqrt(2 * mp.pi))

        def f(psi):
            z = (r * mp.sin(psi) - m1) / s1
            if abs(z) > _CUT:
                return mp.mpf(0)
            h = r * mp.cos(psi)
            return k * mp.exp(-z * z / 2) * _phi_diff((h - m2) / s2, (-h - m2) / s2) * h

        lo = mp.asin(max(-1, min(1, (m1 - _CUT * s1) / r)))
        hi = mp.asin(max(-1, min(1, (m1 + _CUT * s1) / r)))
        pts = {lo, hi}
        if -r < m1 < r:
            pts.add(mp.asin(m1 / r))
        if m2 < r:                                          # the inner step h = m2
            pc = mp.acos(m2 / r)
            pts.update({pc, -pc})
        pts = sorted(p for p in pts if lo <= p <= hi)
        if len(pts) < 2:
            return mp.mpf(0)
        return mp.quad(f, pts)
