"""Settings of the robot-facing runtime: the product default and the paper's preset (its
"Experiment Settings" table)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from .._validation import nonnegative_float, positive_float
from ..errors import InvalidInputError
from ..planning.config import PlannerConfig
from ..tracking.pi_tracker import TrackerConfig

__all__ = ["OnlineConfig"]


def _product_planner() -> PlannerConfig:
    # r = 0.05 makes the cost nearly time (a 3 m/s² burst costs 0.45 s per second of it),
    # so plans through cruise-speed states win over the slow single cubic; 150 nodes
    # take ~2-4 ms here, well inside the 100 ms replanning period.
    return PlannerConfig(tree_size=150, goal_bias=0.1, r=0.05)


def _paper_planner() -> PlannerConfig:
    return PlannerConfig(tree_size=75, goal_bias=0.1, r=0.5)


def _online_tracker() -> TrackerConfig:
    # Paper gains a_P = 3, a_I = 5; the feed-forward velocity is read 75 ms ahead, which
    # compensates the actuator lag (~60 ms) plus half a 60 Hz tick (the paper's future
    # work on using the known subsequent reference). It cuts lag error about tenfold.
    return TrackerConfig(feedforward_lookahead=0.075)


_PREDICTIONS = ("constant", "pursuit")


@dataclass(frozen=True, kw_only=True)
class OnlineConfig:
    """How the :class:`~kinoplan.online.navigator.Navigator` plans and tracks, in one place.

    ``OnlineConfig()`` is the product default: plans within the robot's limits by
    construction, near time-optimal, replanned at 10 Hz *and* whenever the reference in
    force is predicted to collide; ``OnlineConfig.paper()`` is the paper's experiment
    (3 Hz, 75 nodes, r = 0.5, soft limits only), kept for ``kinoplan reproduce``.

    Attributes
    ----------
    f_control : float
        Tracking rate [Hz] (paper: 60) of the episode runner; the Navigator itself runs at
        whatever rate its caller ticks it. A simulator's rate must be a whole multiple.
    f_plan : float
        Periodic replanning rate [Hz] (paper: 3; product: 10, which the ~2 ms planner
        allows easily).
    clock : {"sim", "wall"}
        ``"sim"``: deterministic; a plan is computed synchronously in ``update`` and takes
        effect ``plan_latency`` later (caller's time). ``"wall"``: the planner runs in a
        worker process; ``update`` never waits for it, and the lead time of a request is
        the measured reply latency.
    plan_latency : float
        Time [s] from the snapshot a plan starts from to the moment it takes effect, on the
        sim clock, and the first guess on the wall clock before latency has been measured.
        Each plan starts from the state the current reference predicts for that moment,
        so consecutive plans join smoothly.
    planner_process : bool
        With the wall clock, plan in a worker process (default), so the planner can never
        hold the control loop's interpreter lock; ``False`` plans in a thread.
    reply_deadline : float
        Wall clock: a request not answered within this many seconds [s] means the worker
        hangs; it is killed and restarted, and the robot follows its checked fallbacks.
    planner_batch : bool
        Wall clock with ``planner_process``, on Linux: the worker runs under the
        ``SCHED_BATCH`` policy. It keeps its fair share of the CPU, but a request that
        wakes it no longer lets it preempt the control loop on the loop's core: at
        normal policy that cost the sending tick 1-15 ms at the 90th-99th percentile on
        a 2-core machine, under ``SCHED_BATCH`` 0.1 ms (measured with an 8 ms planner).
    realtime_gc : bool
        Wall clock: after the start-up warm-up, collect garbage once and move everything
        alive into the permanent generation (``gc.freeze``), so later full collections
        do not walk the imported modules' objects (a 77 ms pause was measured in a
        60 Hz loop without it).
    retry_effort : float
        When a cycle finds no plan, it asks once more with this many times the work
        (tree size, samples); 1 disables.
    max_late : float
        A plan that arrives more than this after its effect time is stale and dropped [s].
    deviation_replan : float
        If the robot is farther than this from its reference [m], replan at once, from the
        measured state instead of the reference's prediction.
    horizon_check : float
        Fallback candidates (keep, partial plan, brake, dodges) are checked for contact
        this long past the effect time [s] against the newest observation.
    event_replan : bool
        Check the reference in force against the newest observation at every tick and
        replan at once when it predicts contact within ``contact_horizon`` (beyond the
        paper, whose planner only ran on its clock).
    contact_horizon : float
        [s] See ``event_replan``.
    min_replan_interval : float
        Event-triggered replans are at least this far apart [s].
    emergency_horizon : float
        When contact is predicted within this long after a new plan could take effect
        [s], the safety layer ranks its fallbacks at once, on the tick (a deviation is
        visible ~0.4-0.8 s before contact, and a swerve needs ~0.3 s).
    evasion : bool
        When no plan solves, also consider dodges (maximum-acceleration swerves to either
        side, backwards, ahead) beside keep, partial plan and braking, and take the
        candidate whose first contact is latest. ``False`` keeps the earlier fallbacks.
    brake_decel : float
        Deceleration of the braking fallback [m/s²] (capped at the robot's max_accel).
    safety_margin : float
        Added to every obstacle's radius when planning [m].
    uncertainty_growth : float
        Planning radius growth with prediction time [m/s] (the paper's future work on
        uncertainty). 0.12 m/s with the 10 Hz and event-driven replanning (the paper
        preset, replanning at 3 Hz only, needs 0.25): measured over 12 seeds, 0.25 cost
        0.4 s of median time to goal for no fewer contacts.
    growth_limit : float
        The growth stops at this many extra metres [m] (0.2; paper preset 0.3).
    prediction : {"constant", "pursuit"}
        Obstacle motion model: ``"constant"`` velocity (paper eqs. 3-4) for every robot,
        or ``"pursuit"``: robots seen steering at us for a while are predicted to keep
        heading for where we are (a chaser), the rest at constant velocity.
    respect_limits : bool
        Plan within the Navigator's :class:`~kinoplan.RobotLimits` (hard limits, edges
        fitted by construction). ``False`` is the paper's soft limit through ``r`` alone.
    speed_reserve, accel_reserve : float
        Fractions of the robot's ``max_speed`` / ``max_accel`` the plan may use; the rest
        is headroom for the tracker's feedback. Measured over 200 episodes (seeds
        5000-5199): 0.97 gave a median time to goal 5.6 % above ORCA's, 0.99 3.9 %, with
        contact in 1.0 % and 0.5 % of episodes.
    cruise_seeds : bool
        Seed every plan with the straight accelerate-cruise-brake profile to the goal
        (rest to rest at the reserved limits), so the near-time-optimal route is in the
        tree whenever it is free.
    corridor_seeds : bool
        Also seed a lattice of states beside the straight line, moving along it (a
        sampling heuristic: swerves at speed, which uniform samples rarely hit).
    rotation_max_rate, rotation_max_accel : float or None
        Heading profile limits [rad/s, rad/s²] (paper: 0.75, 0.75); ``None`` uses the
        robot's limits.
    sync_rotation : bool
        Stretch the heading profile to end with the translation.
    goal_tolerance, goal_speed_tolerance : float
        The goal counts as reached within this distance [m] and below this speed [m/s].
    max_time : float
        Episode time limit [s] of the episode runner.
    settle_time : float
        The episode runner keeps simulating this long after the goal is reached [s].
    planner, tracker : PlannerConfig, TrackerConfig
        Their own settings. The product planner uses r = 0.05 and 150 nodes; the paper's
        75 nodes, p = 0.1, r = 0.5. The tracker reads its feed-forward 75 ms ahead.
    """

    f_control: float = 60.0
    f_plan: float = 10.0
    clock: str = "sim"
    plan_latency: float = 0.05
    max_late: float = 0.1
    reply_deadline: float = 0.5
    retry_effort: float = 4.0
    planner_process: bool = True
    planner_batch: bool = True
    realtime_gc: bool = True
    deviation_replan: float = 0.3
    horizon_check: float = 1.5
    event_replan: bool = True
    contact_horizon: float = 1.5
    min_replan_interval: float = 0.05
    emergency_horizon: float = 0.5
    evasion: bool = True
    brake_decel: float = 3.0
    safety_margin: float = 0.1
    uncertainty_growth: float = 0.12
    growth_limit: float = 0.2
    prediction: str = "pursuit"
    respect_limits: bool = True
    speed_reserve: float = 0.99
    accel_reserve: float = 0.9
    cruise_seeds: bool = True
    corridor_seeds: bool = True
    rotation_max_rate: float | None = None
    rotation_max_accel: float | None = None
    sync_rotation: bool = True
    goal_tolerance: float = 0.15
    goal_speed_tolerance: float = 0.3
    max_time: float = 40.0
    settle_time: float = 0.5
    planner: PlannerConfig = field(default_factory=_product_planner)
    tracker: TrackerConfig = field(default_factory=_online_tracker)

    @classmethod
    def paper(cls, **overrides) -> OnlineConfig:
        """The paper's online experiment (its "Experiment Settings" table): 3 Hz planning,
        75 nodes, p = 0.1, r = 0.5, heading limits 0.75 rad/s and 0.75 rad/s², soft
        limits only, constant-velocity prediction, planning on the clock only, and the
        earlier fallbacks (keep, partial, brake). ``overrides`` replace fields."""
        base: dict[str, Any] = dict(
            f_plan=3.0,
            plan_latency=0.1,
            deviation_replan=0.5,
            uncertainty_growth=0.25,
            growth_limit=0.3,
            event_replan=False,
            evasion=False,
            prediction="constant",
            respect_limits=False,
            cruise_seeds=False,
            corridor_seeds=False,
            rotation_max_rate=0.75,
            rotation_max_accel=0.75,
            planner=_paper_planner(),
        )
        base.update(overrides)
        return cls(**base)

    def __post_init__(self):
        for name in (
            "f_control",
            "f_plan",
            "plan_latency",
            "max_late",
            "reply_deadline",
            "deviation_replan",
            "horizon_check",
            "contact_horizon",
            "emergency_horizon",
            "brake_decel",
            "goal_tolerance",
            "goal_speed_tolerance",
            "max_time",
        ):
            object.__setattr__(self, name, positive_float(getattr(self, name), name))
        for name in ("settle_time", "safety_margin", "uncertainty_growth", "growth_limit", "min_replan_interval"):
            object.__setattr__(self, name, nonnegative_float(getattr(self, name), name))
        for name in ("rotation_max_rate", "rotation_max_accel"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, positive_float(getattr(self, name), name))
        for name in ("speed_reserve", "accel_reserve"):
            value = positive_float(getattr(self, name), name)
            if value > 1.0:
                raise InvalidInputError(f"{name}: expected a fraction in (0, 1], got {value}")
            object.__setattr__(self, name, value)
        for name in (
            "planner_process",
            "planner_batch",
            "realtime_gc",
            "event_replan",
            "evasion",
            "respect_limits",
            "cruise_seeds",
            "corridor_seeds",
            "sync_rotation",
        ):
            if not isinstance(getattr(self, name), bool):
                raise InvalidInputError(f"{name}: expected True or False, got {getattr(self, name)!r}")
        object.__setattr__(self, "retry_effort", positive_float(self.retry_effort, "retry_effort"))
        if self.clock not in ("sim", "wall"):
            raise InvalidInputError(f"clock: expected 'sim' or 'wall', got {self.clock!r}")
        if self.prediction not in _PREDICTIONS:
            raise InvalidInputError(f"prediction: expected one of {_PREDICTIONS}, got {self.prediction!r}")
        if self.f_plan > self.f_control:
            raise InvalidInputError(f"f_plan: expected at most f_control = {self.f_control} Hz, got {self.f_plan}")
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
    def plan_period(self) -> float:
        """Seconds between periodic plans."""
        return 1.0 / self.f_plan
