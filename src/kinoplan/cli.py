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


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="kinoplan", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    d = sub.add_parser("demo", help="the paper's online experiment, with figures and animation")
    d.add_argument("--out", type=Path, default=Path("out/demo"))
    d.add_argument("--seed", type=int, default=1)
    d.add_argument("--no-animation", action="store_true", help="skip the GIF (faster)")
    d.add_argument("--sim", choices=["kinematic", "mujoco"], default="kinematic", help="simulator (mujoco: physics)")
    d.add_argument("--frames", action="store_true", help="with --sim mujoco: rendered frames every 1.4 s (needs GL)")

    s = sub.add_parser("simulate", help="one episode; DIR/metrics.json")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--obstacles", type=_nonnegative_int, default=8)
    s.add_argument("--obstacle-speed", type=_nonnegative_float, default=1.5)
    s.add_argument("--tree-size", type=_positive_int, default=75)
    s.add_argument("--clock", choices=["sim", "wall"], default="sim")
    s.add_argument("--sim", choices=["kinematic", "mujoco"], default="kinematic", help="simulator (mujoco: physics)")
    s.add_argument("--planner", default="kinoplan", help="kinoplan, static-replan, direct or sampling")
    s.add_argument("--config", type=Path, default=None, help="TOML file with [planner], [tracker], [sim], [online]")
    s.add_argument("--out", type=Path, default=Path("out/simulate"))

    r = sub.add_parser("reproduce", help="the paper's tables and figures")
    r.add_argument("--out", type=Path, default=Path("out/reproduce"))
    r.add_argument("--quick", action="store_true", help="smaller sweeps (minutes -> seconds)")

    sub.add_parser("warmup", help="compile and cache the planner's kernels now (~10 s, once per install)")

    b = sub.add_parser("bench", help="benchmark suites, with progress bars")
    b.add_argument(
        "suite",
        nargs="?",
        default="all",
        choices=["all", "steering", "world", "planner", "control", "online", "physics"],
    )
    b.add_argument("--out", type=Path, default=Path("out/bench"))
    b.add_argument("--quick", action="store_true")
    b.add_argument("--episodes", type=_positive_int, default=20)
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--sim", choices=["kinematic", "mujoco"], default="kinematic", help="simulator for bench online")
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command in ("bench", "reproduce"):
        # Benchmarks measure compiled speed: compile even on a cold cache (see kinoplan._jit).
        import os

        os.environ.setdefault("KINOPLAN_JIT", "1")
    if args.command == "demo" and args.frames:
        # Headless rendering: EGL (Mesa's software renderer will do), chosen before mujoco loads.
        import os

        os.environ.setdefault("MUJOCO_GL", "egl")
    from .errors import InvalidInputError

    try:
        if args.command == "demo":
            from .experiments.demo import run as run_demo

            run_demo(args.out, seed=args.seed, animation=not args.no_animation, sim=args.sim, frames=args.frames)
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

            run_bench(args.suite, args.out, quick=args.quick, episodes=args.episodes, seed=args.seed, sim=args.sim)
    except InvalidInputError as exc:
        print(f"kinoplan {args.command}: {exc}", file=sys.stderr)
        return 2
    except ImportError as exc:
        if "pip install 'kinoplan[" not in str(exc):  # only the optional extras' own message
            raise
        print(f"kinoplan {args.command}: {exc}", file=sys.stderr)
        return 2
    return 0
