"""Compile and cache kinoplan's kernels: ``python -m kinoplan.warmup`` (or ``kinoplan warmup``).

Started automatically in the background the first time a process finds the cache cold
(see :mod:`kinoplan._jit`); run it by hand after installing to have compiled speed from
the very first plan. Takes ~30-100 s once, by processor (the background compile runs at a
lower priority, :data:`BACKGROUND_NICENESS`); afterwards every process loads the compiled code
from disk in well under a second.
"""

from __future__ import annotations

import importlib
import os
import sys
import time
from pathlib import Path

__all__ = ["BACKGROUND_NICENESS", "lower_priority", "warmup"]


def _kernel_modules() -> list:
    """Every module whose source keys the cache marker (see :mod:`kinoplan._jit`)."""
    # Lazy import: KINOPLAN_JIT=1 must be set before any kernel module is imported.
    from . import _jit

    package = Path(_jit.__file__).resolve().parent
    names = [f"kinoplan.{Path(f).stem}" for f in _jit._KERNEL_FILES]
    for sub in _jit._KERNEL_DIRS:
        names += [f"kinoplan.{sub}.{p.stem}" for p in sorted((package / sub).glob("*.py"))]
    return [importlib.import_module(name) for name in names]


def warmup() -> float:
    """Compile every kernel the planner and the world use; return the seconds it took.

    If the kernel sources changed since the cache was last marked warm, the cache of
    every compiled function is emptied first (:func:`kinoplan._jit.flush_caches`), so
    that a kernel whose unchanged file calls a changed one is compiled again too.
    """
    os.environ["KINOPLAN_JIT"] = "1"
    tick = time.perf_counter()
    # Lazy import: KINOPLAN_JIT=1 must be set before any kernel module is imported.
    from . import _jit

    if not _jit.JIT_ENABLED:
        raise RuntimeError("warmup needs Numba and a process started with KINOPLAN_JIT=1")
    warm = _jit.marker_path("warm")
    if warm is None or not warm.exists():
        _jit.flush_caches(_kernel_modules())
    # Lazy import: KINOPLAN_JIT=1 must be set before any kernel module is imported.
    import numpy as np

    # Lazy import: KINOPLAN_JIT=1 must be set before any kernel module is imported.
    from .online.planners import KinoplanPlanner
    from .world.obstacles import MovingCircle
    from .world.world import World

    KinoplanPlanner(rng=0).warmup()
    world = World(obstacles=(MovingCircle(position=(0.0, 0.0), velocity=(0.5, 0.0), radius=0.5),))
    coeffs = np.zeros((3, 2, 4))
    coeffs[:, 0, 0] = [-2.0, 0.0, 2.0]
    world.first_contact_edges(coeffs, np.zeros(3), np.ones(3))
    _jit.mark_warm()
    return time.perf_counter() - tick


#: Niceness the background compile (``python -m kinoplan.warmup --background``, started by
#: :func:`kinoplan._jit.ensure_warming` on a cold cache) adds to itself: it is work for
#: later, and must not take a core from the loops that drive the robot now.
BACKGROUND_NICENESS = 10


def lower_priority(increment: int = BACKGROUND_NICENESS) -> bool:
    """Make this process nicer by ``increment`` where the system allows it; returns whether it did."""
    try:
        os.nice(increment)
    except (AttributeError, OSError):  # no os.nice (Windows), or not permitted
        return False
    return True


if __name__ == "__main__":
    if "--background" in sys.argv[1:]:
        lower_priority()
    print(f"kinoplan kernels compiled and cached in {warmup():.1f} s")
