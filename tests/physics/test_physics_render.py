"""Headless rendering (MUJOCO_GL=egl, Mesa's software renderer); the simulation needs no GL."""

import os
import subprocess
import sys
import textwrap

import pytest

if os.environ.get("CI", "").lower() == "true":
    import mujoco  # noqa: F401
else:
    pytest.importorskip("mujoco", reason="mujoco is not installed (pip install 'kinoplan[mujoco]')")

SCRIPT = textwrap.dedent(
    """
    import numpy as np
    from kinoplan.physics import paper_scenario
    sim = paper_scenario(1)
    for _ in range(30):
        sim.step([1.0, 0.0, 0.5])
    img = sim.render(width=320, height=240)
    top = sim.render(camera="top", width=320, height=240)
    sim.close()
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    # The carpet is green: in the middle of the top view green dominates.
    mid = top[80:160, 100:220].reshape(-1, 3).astype(float).mean(axis=0)
    assert mid[1] > mid[0] + 30 and mid[1] > mid[2] + 30, mid
    assert img.std() > 10  # not a blank frame
    print("rendered")
    """
)


def test_renders_a_frame_headless():
    env = dict(os.environ, MUJOCO_GL="egl")
    env.pop("PYOPENGL_PLATFORM", None)
    run = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=120)
    if run.returncode != 0 and "rendered" not in run.stdout and os.environ.get("CI", "").lower() != "true":
        if "EGL" in run.stderr or "GL" in run.stderr:
            pytest.skip(f"no EGL/OpenGL here (apt-get install libegl1 libgl1-mesa-dri): {run.stderr[-300:]}")
    assert run.returncode == 0, run.stderr[-2000:]
    assert "rendered" in run.stdout
