"""The ``kinoplan`` command line (also ``python -m kinoplan``).

Sub-commands (DESIGN.md): ``demo``, ``simulate``, ``reproduce``, ``bench``. Each front end
is imported only when its command runs, so ``kinoplan --help`` stays instant.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["main"]


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def _nonnegative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {value}")
    return value


def _nonnegative_float(text: str) -> float:
    value = float(text)
    if not value >= 0.0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text}")
    return value


def _add_recording(p: argparse.ArgumentParser) -> None:
    """``--record FILE.mcap`` and ``--live`` (Foxglove; the ``foxglove`` extra)."""
    p.add_argument("--record", type=Path, default=None, metavar="FILE.mcap", help="write a Foxglove MCAP recording")
    p.add_argument("--live", action="store_true", help="serve a Foxglove WebSocket (ws://HOST:PORT) while it runs")
    p.add_argument("--host", default="127.0.0.1", help="address --live binds (default loopback only)")
    p.add_argument("--port", type=int, default=8765, help="port --live binds")


def _recording(args) -> dict | None:
    if args.record is None and not args.live:
        return None
    return {"path": args.record, "live": args.live, "host": args.host, "port": args.port}


def _split_ros_args(argv: list[str]) -> tuple[list[str], list[str]]:
    """ROS remappings and private parameters (``odom:=/r1/odom``, ``_rate:=30``) apart
    from the options argparse reads."""
    ros = [a for a in argv if ":=" in a]
    return [a for a in argv if ":=" not in a], ros


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="kinoplan", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    d = sub.add_parser("demo", help="the paper's online experiment, with figures and animation")
    d.add_argument("--out", type=Path, default=Path("out/demo"))
    d.add_argument("--seed", type=int, default=1)
    d.add_argument("--no-animation", action="store_true", help="skip the GIF (faster)")
    _add_recording(d)

    s = sub.add_parser("simulate", help="one episode; DIR/metrics.json")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--obstacles", type=_nonnegative_int, default=8)
    s.add_argument("--obstacle-speed", type=_nonnegative_float, default=1.5)
    s.add_argument("--tree-size", type=_positive_int, default=75)
    s.add_argument("--clock", choices=["sim", "wall"], default="sim")
    s.add_argument("--planner", default="kinoplan", help="kinoplan, static-replan, direct or sampling")
    s.add_argument("--config", type=Path, default=None, help="TOML file with [planner], [tracker], [sim], [online]")
    s.add_argument("--out", type=Path, default=Path("out/simulate"))
    _add_recording(s)

    n = sub.add_parser("ros", help="ROS 1 node around the Navigator (odom, goal, obstacles -> cmd_vel)")
    n.add_argument("--seed", type=int, default=0)
    n.add_argument("--config", type=Path, default=None, help="TOML file with [planner], [tracker], [online]")
    _add_recording(n)

    rs = sub.add_parser("ros-sim", help="kinoplan's simulator as a ROS 1 node (odom, obstacles; takes cmd_vel)")
    rs.add_argument("--seed", type=int, default=0)
    rs.add_argument("--obstacles", type=_nonnegative_int, default=8)
    rs.add_argument("--obstacle-speed", type=_nonnegative_float, default=1.5)
    rs.add_argument("--max-time", type=_nonnegative_float, default=None, help="stop after this many simulated s")
    rs.add_argument("--stop-at-goal", action="store_true", help="end 0.5 s after arrival, as an episode does")
    rs.add_argument("--sim-time", action="store_true", help="set /use_sim_time and publish /clock")
    rs.add_argument("--no-obstacle-velocities", action="store_true", help="obstacles without velocities")

    r = sub.add_parser("reproduce", help="the paper's tables and figures")
    r.add_argument("--out", type=Path, default=Path("out/reproduce"))
    r.add_argument("--quick", action="store_true", help="smaller sweeps (minutes -> seconds)")

    sub.add_parser("warmup", help="compile and cache the planner's kernels now (~10 s, once per install)")

    b = sub.add_parser("bench", help="benchmark suites, with progress bars")
    b.add_argument(
        "suite", nargs="?", default="all", choices=["all", "steering", "world", "planner", "control", "online"]
    )
    b.add_argument("--out", type=Path, default=Path("out/bench"))
    b.add_argument("--quick", action="store_true")
    b.add_argument("--episodes", type=_positive_int, default=20)
    b.add_argument("--seed", type=int, default=0)
    return p


def main(argv: list[str] | None = None) -> int:
    argv, ros_argv = _split_ros_args(sys.argv[1:] if argv is None else list(argv))
    args = _parser().parse_args(argv)
    if args.command in ("bench", "reproduce"):
        # Benchmarks measure compiled speed: compile even on a cold cache (see kinoplan._jit).
        import os

        os.environ.setdefault("KINOPLAN_JIT", "1")
    from .errors import InvalidInputError

    try:
        if args.command == "demo":
            from .experiments.demo import run as run_demo

            run_demo(args.out, seed=args.seed, animation=not args.no_animation, recording=_recording(args))
        elif args.command == "simulate":
            from .experiments.episode import run_cli

            run_cli(args)
        elif args.command == "reproduce":
            from .experiments.reproduce import run as run_reproduce

            run_reproduce(args.out, quick=args.quick)
        elif args.command == "warmup":
            import subprocess

            # A fresh interpreter, so compilation is on whatever this one decided.
            env = dict(__import__("os").environ, KINOPLAN_JIT="1")
            return subprocess.call([sys.executable, "-m", "kinoplan.warmup"], env=env)
        elif args.command == "bench":
            from .experiments.bench import run as run_bench

            run_bench(args.suite, args.out, quick=args.quick, episodes=args.episodes, seed=args.seed)
        elif args.command in ("ros", "ros-sim"):
            from .ros import RosUnavailableError

            try:
                if args.command == "ros":
                    from .experiments.episode import load_config
                    from .ros.node import run as run_ros

                    return run_ros(args, load_config(args.config), ros_argv)
                from .ros.sim_node import run as run_ros_sim

                return run_ros_sim(args, ros_argv)
            except RosUnavailableError as exc:
                print(f"kinoplan {args.command}: {exc}", file=sys.stderr)
                return 2
    except InvalidInputError as exc:
        print(f"kinoplan {args.command}: {exc}", file=sys.stderr)
        return 2
    return 0
