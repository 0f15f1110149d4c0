"""Ctrl-C that is never lost.

Python turns SIGINT into ``KeyboardInterrupt`` wherever the main thread happens to be; when
that is a finaliser or a callback from C (h5py, numba's dispatchers), the exception is
printed as "Exception ignored ..." and the work goes on, and the command went on to write
its output (issue 19). :func:`install` (the command line calls it) makes SIGINT also leave a
mark that :func:`check` turns into ``KeyboardInterrupt`` again: the progress callbacks and
:func:`hydrotools.io.datasets.atomic_path` (just before an output replaces its target) call
it, so an interrupted command stops without writing. Without :func:`install` (the Python
API), :func:`check` never raises.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType

_pending = False


def _on_sigint(signum: int, frame: FrameType | None) -> None:
    global _pending
    _pending = True
    raise KeyboardInterrupt


def install() -> None:
    """Mark SIGINT as pending as well as raising ``KeyboardInterrupt`` (main thread only;
    a SIGINT that the process ignores, as in a background job, stays ignored)."""
    global _pending
    _pending = False
    if threading.current_thread() is not threading.main_thread():
        return
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _on_sigint)


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a SIGINT arrived since :func:`install`."""
    if _pending:
        raise KeyboardInterrupt
