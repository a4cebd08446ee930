"""The wall clock: update() never waits for the planner, and a worker that hangs or is
killed at any moment costs the robot nothing: the episode still ends at the goal with
no contact, and the process exits by itself."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.sim import PAPER_GOAL, paper_scenario

DT = 1.0 / 60.0


def _drive_wall(seed, sabotage=None, at=2.0, max_time=25.0):
    """kinoplan's simulator ticked at 60 Hz of wall time, the Navigator on the wall clock."""
    sim = paper_scenario(seed)
    with kp.Navigator(clock="wall", rng=seed) as nav:
        end = time.monotonic() + 60.0
        while not nav.worker_ready and time.monotonic() < end:  # switched on before kick-off
            time.sleep(0.01)
        nav.set_goal([PAPER_GOAL[0], PAPER_GOAL[1], 0.0])
        pids, done = [], False
        t0 = time.perf_counter()
        k = 0
        while k * DT < max_time:
            due = t0 + k * DT
            while time.perf_counter() < due:
                time.sleep(0.001)
            snap = sim.snapshot()
            obs = np.column_stack([snap.obstacle_positions, snap.obstacle_velocities, snap.obstacle_radii])
            cmd = nav.update(k * DT, snap.robot_pose, snap.robot_velocity, obs)
            sim.step(cmd.body)
            if sabotage is not None and not done and k * DT >= at and nav._worker.pid is not None:
                pids.append(nav._worker.pid)
                os.kill(nav._worker.pid, sabotage)
                done = True
            k += 1
            if cmd.status is kp.NavStatus.ARRIVED:
                break
        restarts = nav.worker_restarts
    return sim, cmd, restarts, pids


@pytest.mark.parametrize("sabotage", [signal.SIGSTOP, signal.SIGKILL])
def test_a_hung_or_killed_worker_costs_the_robot_nothing(sabotage):
    sim, cmd, restarts, pids = _drive_wall(2, sabotage=sabotage)
    assert pids, "the worker was sabotaged"
    assert restarts >= 1
    assert cmd.status is kp.NavStatus.ARRIVED
    assert sim.contacts == 0
    for pid in pids:  # the sabotaged child is gone (killed, also when stopped)
        with pytest.raises(ProcessLookupError):
            for _ in range(200):
                os.kill(pid, 0)
                with open(f"/proc/{pid}/stat") as f:
                    if f.read().split()[2] == "Z":
                        raise ProcessLookupError
                time.sleep(0.05)


def test_update_returns_while_the_worker_is_still_planning():
    class Slow:
        name = "slow"

        def __call__(self, request):
            time.sleep(0.3)
            from kinoplan.online.planners import DirectPlanner

            return DirectPlanner()(request)

    with kp.Navigator(clock="wall", planner=Slow(), config=kp.OnlineConfig(planner_process=False)) as nav:
        nav.set_goal([3.0, 0.0, 0.0])
        cmd = nav.update(0.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
        assert nav._inflight is not None  # the request is out, the reply is not in
        assert cmd.status is kp.NavStatus.PLANNING
        assert nav.last_plan is None


def test_a_process_with_a_stopped_worker_exits_by_itself():
    code = textwrap.dedent(
        """
        import os, signal, time
        import kinoplan as kp
        nav = kp.Navigator(clock="wall")
        while not nav.worker_ready:
            time.sleep(0.01)
        os.kill(nav._worker.pid, signal.SIGSTOP)
        print("stopped", flush=True)
        # no close(): the interpreter's exit must still end the child
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "stopped" in proc.stdout


def test_the_wall_clock_rehearses_the_tick_before_kick_off_and_leaves_no_trace():
    import gc

    from kinoplan.online import navigator as navmod

    calls = []
    real = navmod._RehearsalPlanner.__call__

    def counting(self, request):
        calls.append(request.start_time)
        return real(self, request)

    navmod._RehearsalPlanner.__call__ = counting
    try:
        with kp.Navigator(clock="wall", config=kp.OnlineConfig(planner_process=False)) as nav:
            assert len(calls) >= 3  # plans, failed plans and the fallbacks ran
            assert gc.get_freeze_count() > 0
            assert nav.status is kp.NavStatus.IDLE and nav.last_plan is None and not nav.plans
            assert nav.counters == {"events": 0, "emergencies": 0, "late": 0, "worker_restarts": 0}
            assert nav.obstacles.shape == (0, 5)
    finally:
        navmod._RehearsalPlanner.__call__ = real
        gc.unfreeze()
