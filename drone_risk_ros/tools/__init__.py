"""
The tools on top: the ``drone-risk`` command line, plotting, replay, monitor and demo.

They may use every layer below (:mod:`..ros`, :mod:`..tracking`, :mod:`..core`); nothing
below imports them.
"""
