"""
The node's computing threads: how many there are, and the rules under which they share work.

Pure Python, no rclpy. The core's kernels release the GIL (numba ``nogil=True``), so while
one thread is in a kernel another can compute too. The rules that keep the outputs exactly
those of one thread:

- A pair of track and aircraft is never in two computations at once: a computation's tracks
  are *computing* from :meth:`.track_table.TrackTable.take` until its last job is finished
  (or it is released after a failure), and no other computation takes them meanwhile. Each
  fix is assessed alone or in a batch whose results are the same bit for bit
  (:mod:`.fix_assessment`), so which thread computes it, and with which others, changes
  nothing.
- Results are stored and published one computation at a time (:attr:`ComputeThreads.ordered`):
  a track's next computation stores its results only after the previous one's went out, so
  each track's results go out in order, one publication per fix as with one thread, and every
  publication combines results that are all stored.
- A second computation of one aircraft starts only on a full batch
  (:meth:`.track_table.TrackTable.take`): a free thread would otherwise take each fix as it
  came, one a computation, and each computation publishes, at a cost that grows with the
  tracks. Fewer ready fixes are left to the thread computing that aircraft, which takes
  them when it is done (as a single thread would); other aircraft are free to take.
- Memory stays bounded: at most ``count`` computations of at most ``track_table.BATCH``
  fixes each are running; the queues are the tables' own.
"""

import threading
from typing import Callable, List

#: The range of the node parameter ``compute_threads``, and its default.
MIN_COMPUTE_THREADS = 1
MAX_COMPUTE_THREADS = 4
DEFAULT_COMPUTE_THREADS = 1


class ComputeThreads:
    """``count`` threads running ``target`` (each until it returns), and their order lock."""

    def __init__(self, count: int, target: Callable[[], None], name: str) -> None:
        """Create the threads (daemons: a node that fails to stop cannot hang the process)."""
        if not MIN_COMPUTE_THREADS <= count <= MAX_COMPUTE_THREADS:
            raise ValueError(f'compute threads: {count} not in [{MIN_COMPUTE_THREADS}, '
                             f'{MAX_COMPUTE_THREADS}]')
        #: Held while a computation's results are stored and published (see the module).
        self.ordered = threading.Lock()
        self._threads: List[threading.Thread] = [
            threading.Thread(target=target, name=name if count == 1 else f'{name}_{k}',
                             daemon=True) for k in range(count)]

    def __len__(self) -> int:
        """Return the number of threads."""
        return len(self._threads)

    def start(self) -> None:
        """Start every thread."""
        for thread in self._threads:
            thread.start()

    def join(self, timeout: float) -> None:
        """Wait for every thread but the caller's to end, each for at most ``timeout`` s."""
        for thread in self._threads:
            if thread.is_alive() and thread is not threading.current_thread():
                thread.join(timeout=timeout)
