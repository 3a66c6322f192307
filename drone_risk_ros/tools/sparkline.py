"""A series as a line of unicode bars, for the console monitor."""

from typing import Optional, Sequence, Tuple

import numpy as np

BARS = '▁▂▃▄▅▆▇█'


def sparkline(values: Sequence[float], width: int = 60, top: Optional[float] = None,
              times: Optional[Sequence[float]] = None,
              span: Optional[Tuple[float, float]] = None) -> str:
    """
    Draw the values as ``width`` bars, each the maximum of its bin, scaled to ``top``.

    ``top`` defaults to the maximum. With ``times`` and ``span`` the bins cover the time
    span (so the lines of successive series line up in time) and bins without samples are
    blank; otherwise they split the samples evenly. An exact 0 is a blank, so "no risk at
    all" and "tiny risk" look different.
    """
    v = np.asarray(values, dtype=float)
    if v.size == 0 or width <= 0:
        return ''
    if times is None or span is None:
        width = min(width, v.size)
        edges = np.linspace(0, v.size, width + 1).astype(int)
    else:
        t = np.asarray(times, dtype=float)
        lo, hi = span
        cuts = np.linspace(lo, hi, width + 1)
        cuts[-1] = np.inf
        edges = np.searchsorted(t, cuts, side='left')
        edges[0] = np.searchsorted(t, lo, side='left')
    binned = np.array([np.max(v[a:b]) if b > a else 0.0
                       for a, b in zip(edges[:-1], edges[1:])])
    scale = float(np.max(binned)) if top is None else float(top)
    out = []
    for x in binned:
        if not x > 0 or not scale > 0:
            out.append(' ')
        else:
            out.append(BARS[min(int(x / scale * (len(BARS) - 1) + 0.5), len(BARS) - 1)])
    return ''.join(out)
