"""Shared helpers for the tracker tests: an exact kinematic robot, the predicted
closed-loop error of one axis, and heading-profile fakes. (A plain module, not a
conftest, so its name cannot clash with other test folders' helpers.)"""

import math

import numpy as np


def kinematic_step(pose, command, h):
    """Integrate paper eq. (1) exactly for a body-frame command held constant for ``h``:
    θ(s) = θ + r s and the world velocity is the body velocity rotated by θ(s)."""
    x, y, th = pose
    u, v, r = command
    if abs(r) < 1e-12:
        ic, is_ = math.cos(th) * h, math.sin(th) * h
    else:
        ic = (math.sin(th + r * h) - math.sin(th)) / r
        is_ = -(math.cos(th + r * h) - math.cos(th)) / r
    return np.array([x + u * ic - v * is_, y + u * is_ + v * ic, th + r * h])


def predicted_error(t, e0, a_p=3.0, a_i=5.0):
    """Solution of e'' + a_P e' + a_I e = 0 with e(0) = e0 and, as the integral starts at
    zero, e'(0) = -a_P e0 (underdamped for the paper's gains)."""
    t = np.asarray(t, dtype=np.float64)[..., None]
    e0 = np.asarray(e0, dtype=np.float64)
    sigma = a_p / 2.0
    omega = math.sqrt(a_i - sigma**2)
    c2 = (-a_p * e0 + sigma * e0) / omega
    return np.exp(-sigma * t) * (e0 * np.cos(omega * t) + c2 * np.sin(omega * t))


class LinearHeading:
    """θ(s) = θ0 + ω s: a HeadingProfile fake that never holds."""

    def __init__(self, theta0, omega):
        self.theta0, self.omega = theta0, omega

    def angle(self, t):
        return self.theta0 + self.omega * np.asarray(t, dtype=np.float64)

    def rate(self, t):
        return np.full(np.shape(t), self.omega)


class WavyHeading:
    """θ(s) = a sin(w s) + b: a smooth HeadingProfile fake."""

    def __init__(self, a, w, b=0.0):
        self.a, self.w, self.b = a, w, b

    def angle(self, t):
        return self.a * np.sin(self.w * np.asarray(t, dtype=np.float64)) + self.b

    def rate(self, t):
        return self.a * self.w * np.cos(self.w * np.asarray(t, dtype=np.float64))
