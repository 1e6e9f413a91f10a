"""Process-wide settings the real-time entry points make once (not each mission).

:func:`frozen_gc`: a real-time process moves what it has allocated so far out of the
garbage collector's way (``gc.freeze``), so a full collection does not stall every control
loop of the process for tens of ms. Per mission it would be wrong: in a fleet the first
mission to finish would unfreeze for all. Nested uses share one freeze.
"""

from __future__ import annotations

import contextlib
import gc
from collections.abc import Iterator

_depth = 0


@contextlib.contextmanager
def frozen_gc() -> Iterator[None]:
    """Collect and freeze on entry of the outermost use; unfreeze when it exits."""
    global _depth
    if _depth == 0:
        gc.collect()
        gc.freeze()
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if _depth == 0:  # let a long-lived process free what the runs held
            gc.unfreeze()
