"""kinoplan.dynamics: steering (double integrator), hard limits and fitted edges,
straight-line cruise profiles, braking and rotation profiles.

Names are imported lazily (the kernels load Numba).
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "DoubleIntegrator": "kinoplan.dynamics.double_integrator",
    "TranslationLimits": "kinoplan.dynamics.limits",
    "cruise_profile": "kinoplan.dynamics.cruise",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'kinoplan.dynamics' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
