"""Pool workers that end when the process that started them dies.

A parent killed with SIGTERM or SIGKILL runs no clean-up, and a ``spawn`` pool's workers would go on
rendering or rolling out for minutes on cores the next job needs. Pass :func:`exit_with_parent` as a
pool's ``initializer`` with ``initargs=(os.getpid(),)``: each worker then checks every
``PARENT_POLL_S`` seconds (a daemon thread) and exits once it has been re-parented. Its results are
written atomically, so an interrupted one leaves nothing half-written; the parent's resume redoes it.
"""

from __future__ import annotations

import os
import threading
import time

PARENT_POLL_S = 1.0  # how often a worker checks that the process that started it is alive


def exit_with_parent(parent: int, poll_s: float = PARENT_POLL_S) -> None:
    """Start a daemon thread that ends this process once ``parent`` is no longer its parent."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()
