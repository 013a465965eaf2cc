"""Worker processes that never outlive the magfin process that started them."""

from __future__ import annotations

import os


def die_with_parent(parent: int | None = None) -> None:
    """Pool initializer: the kernel kills this worker when its parent dies, even by SIGKILL
    (Linux ``prctl(PR_SET_PDEATHSIG)``); and a worker whose parent (pid ``parent``, if given)
    died while it was starting ends at once. Used by ``reproduce`` and ``sweep``.

    Parameters
    ----------
    parent : int or None
        Process id of the parent that started the pool; None skips the check that it is alive.
    """
    import ctypes
    import signal
    import sys

    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if parent is not None and os.getppid() != parent:
        os._exit(1)
    # a forked worker inherits its parent's Python handlers: SIGTERM (the pool's terminate) ends
    # it at once, and a Ctrl-C at the terminal is the parent's to act on (it stops the pool)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
