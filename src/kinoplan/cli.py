"""The ``kinoplan`` command line (also ``python -m kinoplan``).

Sub-commands: ``demo``, ``simulate``, ``reproduce``, ``bench``, ``sweep``, ``ros``, ``ros-sim``,
``warmup`` (the README's "Command line" lists their flags). Each front end
is imported only when its command runs, so ``kinoplan --help`` stays instant.

The command line keeps its word: every argument is checked before any work, and a bad
one ends the command with exit code 2 and one line on stderr,
``kinoplan <command>: <argument>: expected ..., got ...``; nothing has run and nothing
has been written then.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

from .errors import InvalidInputError

if TYPE_CHECKING:
    from .experiments import settings

__all__ = ["MAX_EPISODES", "MAX_WORKERS", "main"]

#: Most local worker processes ``kinoplan sweep --workers`` starts: more than any machine
#: has cores, few enough that a typo (``--workers 100000``) cannot fork-bomb it.
MAX_WORKERS = 1024

#: Most episodes ``kinoplan bench online`` accepts per planner: each takes seconds, and
#: the suite runs five variants, so 1000 is already hours of work.
MAX_EPISODES = 1000
#: Most rounds ``kinoplan bench --rounds`` accepts (a 10 000-node plan per seed and round).
MAX_ROUNDS = 20

_SIMULATE_EPILOG = """\
Settings: a --config file's values hold unless the matching flag is given; then the flag
wins. A [sim] section overrides only the keys it names on top of the paper's scenario.
--tree-size (and [planner] tree_size) is capped at 2000 nodes: on the sim clock a plan is
never cut by time and its cost grows about quadratically with the tree.

Memory: the per-tick log (poses, references, commands at 60 Hz, written to
DIR/episode.npz) is kept in memory and grows with the episode's length, about 0.1 MB
per simulated second (a 1200 s episode: ~130 MB more); [online] max_time bounds it.
"""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``kinoplan <command>: <argument>: expected ..., got ...``."""

    def error(self, message: str) -> NoReturn:
        choice = re.match(r"argument (\S+): invalid choice: (.*) \(choose from (.*)\)$", message)
        if choice:
            message = f"{choice.group(1)}: expected one of {choice.group(3)}, got {choice.group(2)}"
        else:
            message = re.sub(r"^argument (\S+): ", r"\1: ", message)
        self.exit(2, f"{self.prog}: {' '.join(message.split())}\n")


def _int_in(minimum: int, maximum: int | None = None):
    """An argparse type: an integer in ``[minimum, maximum]``."""
    expected = f"an integer >= {minimum}" if maximum is None else f"an integer in [{minimum}, {maximum}]"

    def parse(text: str) -> int:
        try:
            value = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
        if value < minimum or (maximum is not None and value > maximum):
            raise argparse.ArgumentTypeError(f"expected {expected}, got {value}")
        return value

    return parse


def _nonnegative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}") from None
    if not 0.0 <= value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


_seed = _int_in(0)  # numpy's SeedSequence takes integers >= 0 (of any size)


def _add_recording(p: argparse.ArgumentParser) -> None:
    """``--record FILE.mcap`` and ``--live`` (Foxglove; the ``foxglove`` extra)."""
    p.add_argument("--record", type=Path, default=None, metavar="FILE.mcap", help="write a Foxglove MCAP recording")
    p.add_argument("--live", action="store_true", help="serve a Foxglove WebSocket (ws://HOST:PORT)")
    p.add_argument("--host", default="127.0.0.1", help="address --live binds (default: loopback only)")
    p.add_argument("--port", type=_int_in(0, 65535), default=8765, help="port --live binds (0: any free one)")


def _recording(args) -> dict | None:
    if args.record is None and not args.live:
        return None
    return {"path": args.record, "live": args.live, "host": args.host, "port": args.port}


def _split_ros_args(argv: list[str]) -> tuple[list[str], list[str]]:
    """ROS remappings and private parameters (``odom:=/r1/odom``, ``_rate:=30``) apart
    from the options argparse reads (only for ``ros`` and ``ros-sim``)."""
    if not argv or argv[0] not in ("ros", "ros-sim"):
        return argv, []
    return [a for a in argv if ":=" not in a], [a for a in argv if ":=" in a]


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="kinoplan", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)

    d = sub.add_parser("demo", help="the paper's online experiment, with figures and animation")
    d.add_argument("--out", type=Path, default=Path("out/demo"))
    d.add_argument("--seed", type=_seed, default=1)
    d.add_argument("--no-animation", action="store_true", help="skip the GIF (faster)")
    d.add_argument(
        "--preset", choices=["product", "paper"], default="product", help="runtime settings (default: product)"
    )
    d.add_argument("--sim", choices=["kinematic", "mujoco"], default="kinematic", help="simulator (mujoco: physics)")
    d.add_argument("--frames", action="store_true", help="with --sim mujoco: rendered frames every 1.4 s (needs GL)")
    _add_recording(d)

    s = sub.add_parser(
        "simulate",
        help="one episode; DIR/metrics.json",
        description="One episode of the paper's scenario; writes DIR/metrics.json and DIR/episode.npz.",
        epilog=_SIMULATE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    # Defaults of None mean "not given": the --config file, else the paper's scenario, holds.
    s.add_argument("--seed", type=_seed, default=0)
    s.add_argument("--obstacles", type=_int_in(0), default=None, help="moving robots (default 8)")
    s.add_argument("--obstacle-speed", type=_nonnegative_float, default=None, help="their top speed [m/s] (1.5)")
    s.add_argument("--tree-size", type=_int_in(1), default=None, help="RRT* nodes per plan (75; at most 2000)")
    s.add_argument("--clock", choices=["sim", "wall"], default=None, help="sim (deterministic; the default) or wall")
    s.add_argument("--sim", choices=["kinematic", "mujoco"], default="kinematic", help="simulator (mujoco: physics)")
    s.add_argument("--planner", default="kinoplan", help="kinoplan, static-replan, direct or sampling")
    s.add_argument("--config", type=Path, default=None, help="TOML file with [planner], [tracker], [sim], [online]")
    s.add_argument("--out", type=Path, default=Path("out/simulate"))
    _add_recording(s)

    n = sub.add_parser("ros", help="ROS 1 node around the Navigator (odom, goal, obstacles -> cmd_vel)")
    n.add_argument("--seed", type=_seed, default=0)
    n.add_argument("--config", type=Path, default=None, help="TOML file with [planner], [tracker], [online]")
    _add_recording(n)

    rs = sub.add_parser("ros-sim", help="kinoplan's simulator as a ROS 1 node (odom, obstacles; takes cmd_vel)")
    rs.add_argument("--seed", type=_seed, default=0)
    rs.add_argument("--obstacles", type=_int_in(0), default=8)
    rs.add_argument("--obstacle-speed", type=_nonnegative_float, default=1.5)
    rs.add_argument("--max-time", type=_nonnegative_float, default=None, help="stop after this many simulated s")
    rs.add_argument("--stop-at-goal", action="store_true", help="end 0.5 s after arrival, as an episode does")
    rs.add_argument("--sim-time", action="store_true", help="set /use_sim_time and publish /clock")
    rs.add_argument("--no-obstacle-velocities", action="store_true", help="obstacles without velocities")

    r = sub.add_parser("reproduce", help="the paper's tables and figures")
    r.add_argument("--out", type=Path, default=Path("out/reproduce"))
    r.add_argument("--quick", action="store_true", help="smaller sweeps (minutes -> seconds)")

    sub.add_parser("warmup", help="compile and cache the planner's kernels now (~30 s, once per install)")

    b = sub.add_parser("bench", help="benchmark suites, with progress bars")
    b.add_argument(
        "suite",
        nargs="?",
        default="all",
        choices=[
            "all",
            "steering",
            "world",
            "planner",
            "phases",
            "control",
            "online",
            "orca-world",
            "soak",
            "soak-drive",
            "sweep",
            "physics",
            "recording",
            "ros",
        ],
        help="phases, orca-world, soak, soak-drive, sweep, physics, recording and ros are not part of 'all' (they "
        "take minutes to an hour; physics needs the mujoco and gym extras, recording the foxglove extra, ros ROS 1)",
    )
    b.add_argument("--out", type=Path, default=Path("out/bench"))
    b.add_argument("--quick", action="store_true")
    b.add_argument(
        "--episodes",
        type=_int_in(1, MAX_EPISODES),
        default=20,
        help="per planner (at most 1000); bench sweep: per timed run; bench recording: seeds on the simulated "
        "clock (at most 5; 2 of them also on the wall clock)",
    )
    b.add_argument("--seed", type=_seed, default=0)
    b.add_argument(
        "--rounds",
        type=_int_in(1, MAX_ROUNDS),
        default=None,
        help=f"bench planner's scaling rows and bench phases: rounds over all sizes, each seed's fastest kept "
        f"(default 2, bench phases --quick 1; at most {MAX_ROUNDS}); more where the machine is busy or drifts",
    )
    b.add_argument("--sim", choices=["kinematic", "mujoco"], default="kinematic", help="simulator for bench online")
    b.add_argument(
        "--planners",
        default=None,
        help="bench online: comma-separated rows (default all: kinoplan,paper,kinoplan-cv,sampling,"
        "static-replan,direct,orca)",
    )
    b.add_argument("--scheduler", default=None, help="bench online on a Dask cluster, tcp://HOST:PORT")

    w = sub.add_parser("sweep", help="seeded episodes over a grid of settings; resumable, local or Dask")
    w.add_argument("--config", type=Path, required=True, help="sweep TOML: [sweep], [grid] and/or [[list]]")
    w.add_argument("--scheduler", default=None, help="a Dask scheduler tcp://HOST:PORT (default: local processes)")
    w.add_argument(
        "--workers", type=_int_in(1, MAX_WORKERS), default=None, help="local worker processes (default: cores)"
    )
    w.add_argument("--out", type=Path, default=None, help="output folder (default: [sweep] output)")
    w.add_argument("--no-plots", action="store_true", help="skip sweep.png")
    return p


def check_out_dir(path: Path, name: str = "--out") -> None:
    """Refuse an output directory that cannot be used, before any work.

    ``path`` may exist (as a directory) or not; it must not be a file or lie under one,
    and the nearest existing directory must accept a new file (probed with a temporary
    file that is removed at once, so permissions, read-only mounts and /proc all count).
    """
    text = str(path)
    try:
        if path.exists() and not path.is_dir():
            raise InvalidInputError(f"{name}: expected a directory (existing or new), got an existing file {text!r}")
        anc = path
        while not anc.exists() and anc.parent != anc:
            anc = anc.parent
        if not anc.is_dir():
            raise InvalidInputError(f"{name}: expected a directory path, got {text!r} under the file {str(anc)!r}")
        with tempfile.TemporaryFile(dir=anc):
            pass
    except InvalidInputError:
        raise
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise InvalidInputError(f"{name}: expected a writable directory, got {text!r} ({reason})") from None


def _check_scheduler(address: str) -> None:
    """A Dask scheduler address ``tcp://HOST:PORT`` (or ``tls://``), with distributed installed."""

    m = re.fullmatch(r"(tcp|tls)://([^\s/:]+|\[[0-9a-fA-F:]+\]):(\d{1,5})", address)
    if m is None or not 0 < int(m.group(3)) < 65536:
        raise InvalidInputError(f"--scheduler: expected a Dask address tcp://HOST:PORT, got {address!r}")
    if importlib.util.find_spec("distributed") is None:
        raise InvalidInputError(
            f"--scheduler: expected the optional Dask client (pip install 'kinoplan[dask]'), got {address!r} without it"
        )


def _check(args) -> settings.Settings | None:
    """Check everything the command needs before it starts; returns resolved settings or None."""
    # Front ends are imported in the branch of their command (see the module docstring).
    if getattr(args, "out", None) is not None:
        check_out_dir(args.out)
    if getattr(args, "scheduler", None) is not None:
        _check_scheduler(args.scheduler)
    if args.command == "sweep":
        from .experiments.sweep import load_sweep

        config = load_sweep(args.config, output=args.out)  # refuses a bad file before any work
        if args.out is None:
            check_out_dir(config.output, "[sweep] output")
    if args.command == "bench" and args.rounds is not None and args.suite not in ("all", "planner", "phases"):
        raise InvalidInputError(
            f"--rounds: expected only with the planner or phases suite (or all), got suite {args.suite!r}"
        )
    if args.command == "bench" and args.planners is not None:
        from .experiments.bench_online import PLANNER_NAMES

        names = [p.strip() for p in args.planners.split(",") if p.strip()]
        unknown = [p for p in names if p not in PLANNER_NAMES]
        if not names or unknown:
            got = repr(args.planners) if not names else f"{unknown[0]!r}"
            raise InvalidInputError(
                f"--planners: expected comma-separated names of {', '.join(PLANNER_NAMES)}, got {got}"
            )
        if args.suite not in ("all", "online"):
            raise InvalidInputError(
                f"--planners: expected only with the online suite (or all), got suite {args.suite!r}"
            )
        if "orca" in names:
            from .online.orca import orca_available

            if not orca_available():
                raise InvalidInputError(
                    "--planners: expected rows whose dependencies are installed, got 'orca' without the optional "
                    "pyrvo (pip install 'kinoplan[orca]')"
                )
        args.planners = names
    if getattr(args, "record", None) is not None:
        check_out_dir(args.record.parent, "--record")
        if args.record.is_dir():
            raise InvalidInputError(f"--record: expected a file path (FILE.mcap), got a directory {str(args.record)!r}")
    if args.command == "ros-sim":
        from .experiments.settings import MAX_OBSTACLE_SPEED

        if args.obstacle_speed > MAX_OBSTACLE_SPEED:
            raise InvalidInputError(
                f"--obstacle-speed: expected at most {MAX_OBSTACLE_SPEED:g} m/s, got {args.obstacle_speed!r}"
            )
    if args.command == "ros":
        from .experiments import settings

        settings.read_config(args.config)  # a bad file is refused here, before any node starts
    if args.command == "simulate":
        from .experiments import settings
        from .online.planners import PLANNERS

        if args.planner not in PLANNERS:
            raise InvalidInputError(f"--planner: expected one of {sorted(PLANNERS)}, got {args.planner!r}")
        return settings.load(
            args.config,
            tree_size=args.tree_size,
            n_obstacles=args.obstacles,
            obstacle_speed=args.obstacle_speed,
            clock=args.clock,
        )
    return None


def main(argv: list[str] | None = None) -> int:
    parser = _parser()
    argv, ros_argv = _split_ros_args(sys.argv[1:] if argv is None else list(argv))
    args, extra = parser.parse_known_args(argv)
    if extra:
        parser.exit(
            2,
            f"kinoplan {args.command}: {extra[0]}: expected an argument of `kinoplan {args.command} --help`, "
            f"got an unknown one\n",
        )
    if args.command in ("bench", "reproduce", "sweep"):
        # Benchmarks measure compiled speed: compile even on a cold cache (see kinoplan._jit).
        os.environ.setdefault("KINOPLAN_JIT", "1")
    if args.command == "demo" and args.frames:
        # Headless rendering: EGL (Mesa's software renderer will do), chosen before mujoco loads.
        os.environ.setdefault("MUJOCO_GL", "egl")

    try:  # each command imports its front end here, so `kinoplan --help` stays instant
        resolved = _check(args)
        if args.command == "demo":
            from .experiments.demo import run as run_demo

            run_demo(
                args.out,
                seed=args.seed,
                animation=not args.no_animation,
                preset=args.preset,
                sim=args.sim,
                frames=args.frames,
                recording=_recording(args),
            )
        elif args.command == "simulate":
            from .experiments.episode import run_cli

            run_cli(args, resolved)
        elif args.command == "reproduce":
            from .experiments.reproduce import run as run_reproduce

            run_reproduce(args.out, quick=args.quick)
        elif args.command == "warmup":
            import subprocess  # ~5 ms of import that `kinoplan --help` need not pay

            # A fresh interpreter, so compilation is on whatever this one decided.
            env = dict(os.environ, KINOPLAN_JIT="1")
            return subprocess.call([sys.executable, "-m", "kinoplan.warmup"], env=env)
        elif args.command == "bench":
            from .experiments.bench import run as run_bench

            run_bench(
                args.suite,
                args.out,
                quick=args.quick,
                episodes=args.episodes,
                seed=args.seed,
                planners=args.planners,
                scheduler=args.scheduler,
                sim=args.sim,
                rounds=args.rounds,
            )
        elif args.command == "sweep":
            from .experiments.sweep import run_cli as run_sweep

            run_sweep(args)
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
        print(f"kinoplan {args.command}: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except ImportError as exc:
        if "pip install 'kinoplan[" not in str(exc):  # only the optional extras' own message
            raise
        print(f"kinoplan {args.command}: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. the disk filled up while writing: not an argument error
        print(f"kinoplan {args.command}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"kinoplan {args.command}: interrupted", file=sys.stderr)
        return 130
    return 0
