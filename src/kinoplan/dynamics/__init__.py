"""kinoplan.dynamics: steering (double integrator), hard limits and fitted edges,
straight-line cruise profiles, braking and rotation profiles.

Names are imported lazily (the kernels load Numba).
"""

from __future__ import annotations

from .._lazy import lazy_namespace

_EXPORTS = {
    "DoubleIntegrator": "kinoplan.dynamics.double_integrator",
    "solve_tau": "kinoplan.dynamics.double_integrator",
    "TranslationLimits": "kinoplan.dynamics.limits",
    "fit_duration": "kinoplan.dynamics.limits",
    "cruise_profile": "kinoplan.dynamics.cruise",
    "braking_trajectory": "kinoplan.dynamics.braking",
    "RotationProfile": "kinoplan.dynamics.rotation",
    "rotation_profile": "kinoplan.dynamics.rotation",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = lazy_namespace(__name__, _EXPORTS)
