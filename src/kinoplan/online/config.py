"""Settings of the online planning-and-tracking loop (paper Table "Experiment Settings")."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .._validation import nonnegative_float, positive_float
from ..errors import InvalidInputError
from ..planning.config import PlannerConfig
from ..tracking.pi_tracker import TrackerConfig

__all__ = ["OnlineConfig"]


def _paper_planner() -> PlannerConfig:
    return PlannerConfig(tree_size=75, goal_bias=0.1, r=0.5)


def _online_tracker() -> TrackerConfig:
    # Paper gains a_P = 3, a_I = 5; the feed-forward velocity is read 75 ms ahead, which
    # compensates the actuator lag (~60 ms) plus half a 60 Hz tick (the paper's future
    # work on using the known subsequent reference). It cuts lag error about tenfold.
    return TrackerConfig(feedforward_lookahead=0.075)


@dataclass(frozen=True, kw_only=True)
class OnlineConfig:
    """How planner, tracker and simulator run together.

    Attributes
    ----------
    f_control : float
        Tracking rate [Hz] (paper: 60). The simulator steps at its own ``dt``; its rate
        must be a whole multiple of ``f_control``.
    f_plan : float
        Planning rate [Hz] (paper: 3).
    clock : {"sim", "wall"}
        ``"sim"``: deterministic; every plan is charged ``plan_latency`` of simulated time
        (it is computed at ``t`` and takes effect at ``t + plan_latency``); the planner
        stops by tree size only, never by the wall clock. ``"wall"``: real time, the
        planner runs in its own thread beside the 60 Hz control loop with a wall-clock
        budget of ``plan_latency``.
    plan_latency : float
        Time [s] from the snapshot a plan starts from to the moment it takes effect.
        Each plan starts from the state the current reference predicts for that moment,
        so consecutive plans join smoothly. 0.1 s covers the planner's compute time with
        margin (median a few ms) and stays well inside the 1/3 s plan period.
    planner_process : bool
        With the wall clock, run the planner in its own process (default), so that it
        can never hold the control loop's interpreter lock; ``False`` runs it in a thread
        of the control process (its compiled loop releases the GIL, its Python glue does
        not).
    retry_effort : float
        When a cycle finds no plan, it asks once more with this many times the work
        (tree size for the RRT*, samples for the sampler; 1 disables). The paper's 75
        nodes take ~1 ms here, so a 300-node retry fits easily in the latency budget and
        turns most "no solution" cycles, which in traffic end in a fallback, into plans.
    max_late : float
        A plan that arrives (wall clock) more than this after its effect time is stale
        and dropped [s]; the robot keeps its last safe reference.
    deviation_replan : float
        If the robot is farther than this from its reference [m], the next plan starts
        from the measured state instead of the reference's prediction.
    horizon_check : float
        When a plan fails, the current reference is kept only if it is free of contact
        for this long past the effect time [s] (against the new snapshot); otherwise the
        robot brakes.
    brake_decel : float
        Deceleration of the fallback braking motion [m/s²].
    safety_margin : float
        Added to every obstacle's radius when planning [m]: room for tracking error
        (a few cm with the look-ahead tracker) and the 60 Hz sampling of commands.
    uncertainty_growth : float
        Planning radius growth with prediction time [m/s] (the paper's future work on
        uncertainty): other robots do not keep a constant velocity, and the error of
        that prediction grows with how far ahead it is used. 0.25 m/s covers a robot
        braking or swerving at ~1 m/s² over the 1/3 s until the next plan, with margin
        for the second after it, and still lets the planner pass between robots.
    growth_limit : float
        The growth stops at this many extra metres [m]: predictions seconds ahead are
        replanned long before they matter, and an ever-growing disc would wall off the
        goal (the planner then finds no solution and the robot stops in traffic).
    rotation_max_rate, rotation_max_accel : float
        Heading profile limits (paper: 0.75 rad/s, 0.75 rad/s²).
    sync_rotation : bool
        Stretch the heading profile to end with the translation (the paper's future work
        on synchronising rotation), instead of turning as fast as possible.
    goal_tolerance, goal_speed_tolerance : float
        The goal counts as reached within this distance [m] and below this speed [m/s].
    max_time : float
        Episode time limit [s].
    settle_time : float
        Keep simulating this long after the goal is reached [s] (shows it stays).
    planner, tracker : PlannerConfig, TrackerConfig
        Their own settings (paper defaults: tree size 75, p = 0.1, r = 0.5; a_P = 3, a_I = 5;
        the tracker reads its feed-forward 75 ms ahead to cover actuator lag).
    """

    f_control: float = 60.0
    f_plan: float = 3.0
    clock: str = "sim"
    plan_latency: float = 0.1
    max_late: float = 0.1
    retry_effort: float = 4.0
    planner_process: bool = True
    deviation_replan: float = 0.5
    horizon_check: float = 1.5
    brake_decel: float = 3.0
    safety_margin: float = 0.1
    uncertainty_growth: float = 0.25
    growth_limit: float = 0.3
    rotation_max_rate: float = 0.75
    rotation_max_accel: float = 0.75
    sync_rotation: bool = True
    goal_tolerance: float = 0.15
    goal_speed_tolerance: float = 0.3
    max_time: float = 40.0
    settle_time: float = 0.5
    planner: PlannerConfig = field(default_factory=_paper_planner)
    tracker: TrackerConfig = field(default_factory=_online_tracker)

    def __post_init__(self):
        for name in (
            "f_control",
            "f_plan",
            "plan_latency",
            "max_late",
            "deviation_replan",
            "horizon_check",
            "brake_decel",
            "rotation_max_rate",
            "rotation_max_accel",
            "goal_tolerance",
            "goal_speed_tolerance",
            "max_time",
        ):
            object.__setattr__(self, name, positive_float(getattr(self, name), name))
        for name in ("settle_time", "safety_margin", "uncertainty_growth", "growth_limit"):
            object.__setattr__(self, name, nonnegative_float(getattr(self, name), name))
        object.__setattr__(self, "retry_effort", positive_float(self.retry_effort, "retry_effort"))
        if self.clock not in ("sim", "wall"):
            raise InvalidInputError(f"clock: expected 'sim' or 'wall', got {self.clock!r}")
        if self.f_plan > self.f_control:
            raise InvalidInputError(f"f_plan: expected at most f_control = {self.f_control} Hz, got {self.f_plan}")
        ratio = self.f_control / self.f_plan
        if abs(ratio - round(ratio)) > 1e-9:
            raise InvalidInputError(f"f_plan: expected f_control / f_plan to be a whole number, got {ratio:g}")
        if self.plan_latency >= 1.0 / self.f_plan + 1e-12:
            raise InvalidInputError(
                f"plan_latency: expected less than the plan period {1.0 / self.f_plan:.4g} s, got {self.plan_latency}"
            )
        if not isinstance(self.planner, PlannerConfig):
            raise InvalidInputError(f"planner: expected a PlannerConfig, got {type(self.planner).__name__}")
        if not isinstance(self.tracker, TrackerConfig):
            raise InvalidInputError(f"tracker: expected a TrackerConfig, got {type(self.tracker).__name__}")
        if not math.isfinite(self.max_time):
            raise InvalidInputError("max_time: expected a finite number")

    @property
    def control_dt(self) -> float:
        return 1.0 / self.f_control

    @property
    def plan_every(self) -> int:
        """Control ticks per plan cycle."""
        return round(self.f_control / self.f_plan)

    @property
    def latency_ticks(self) -> int:
        """Control ticks from a snapshot to its plan's effect (``plan_latency`` rounded up)."""
        return max(1, math.ceil(self.plan_latency * self.f_control - 1e-9))
