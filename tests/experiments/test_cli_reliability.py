"""The command line keeps its word (issue 10, C1-C7): bad arguments end with exit code 2 and
one line naming the argument, checked before any work; plus argv fuzzing."""

import contextlib
import io
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

import kinoplan.experiments.bench as bench_mod
import kinoplan.experiments.demo as demo_mod
import kinoplan.experiments.episode as episode_mod
import kinoplan.experiments.reproduce as reproduce_mod
import kinoplan.experiments.sweep as sweep_mod
from fuzzing import fuzz
from kinoplan.cli import main

COMMANDS = ["simulate", "demo", "bench", "reproduce"]


def _kinoplan(*args, cwd=None, timeout=600, env=None):
    return subprocess.run(
        [sys.executable, "-m", "kinoplan", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        env=None if env is None else {**os.environ, **env},
    )


class _Ran(Exception):
    """A command's work was started."""


@contextlib.contextmanager
def _no_work():
    """Replace every command's work with a tripwire: a test that expects a refusal fails
    if any work starts, and a valid command line ends at the tripwire."""

    def tripwire(*args, **kwargs):
        raise _Ran

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(demo_mod, "run", tripwire)
        mp.setattr(episode_mod, "episode", tripwire)
        mp.setattr(reproduce_mod, "run", tripwire)
        mp.setattr(bench_mod, "run", tripwire)
        mp.setattr(sweep_mod, "run", tripwire)
        yield


def _run(argv):
    """``main(argv)`` in-process: (exit code or "ran", stderr text)."""
    err = io.StringIO()
    with _no_work(), contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except _Ran:
            code = "ran"
        except SystemExit as exc:
            code = exc.code
    return code, err.getvalue()


def _bad_outs(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    return {
        "existing file": (str(afile), "expected a directory (existing or new), got an existing file"),
        "under a file": (str(afile / "sub" / "dir"), "under the file"),
        "unwritable": ("/proc/kinoplan-out", "expected a writable directory"),  # refused even to root
    }


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("case", ["existing file", "under a file", "unwritable"])
def test_bad_out_is_refused_before_any_work(tmp_path, command, case):
    out, match = _bad_outs(tmp_path)[case]
    code, err = _run([command, "--out", out])
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith(f"kinoplan {command}: --out: ") and match in err


@pytest.mark.parametrize("command", ["simulate", "demo", "bench"])
@pytest.mark.parametrize("seed", ["-1", "x", "1.5", ""])
def test_bad_seed_is_refused(tmp_path, command, seed):
    code, err = _run([command, "--seed", seed, "--out", str(tmp_path / "o")])
    assert code == 2
    assert err.startswith(f"kinoplan {command}: --seed: expected an integer >= 0, got") and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda d: str(d), "got a directory"),
        (lambda d: "/dev/zero", "got a special file"),
        (lambda d: (d / "b.toml").write_bytes(b"\xff[planner]\n") and str(d / "b.toml"), "expected a UTF-8 text file"),
        (lambda d: (d / "p.toml").write_text("planner = 5\n") and str(d / "p.toml"), "expected a table of settings"),
        (lambda d: "a\x00b", "expected a file path"),
        (lambda d: str(d / "missing.toml"), "got a missing path"),
    ],
)
def test_bad_config_is_refused_before_any_work(tmp_path, make, match):
    code, err = _run(["simulate", "--config", make(tmp_path), "--out", str(tmp_path / "o")])
    assert code == 2 and err.startswith("kinoplan simulate: --config: ") and match in err
    assert err.count("\n") == 1


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["simulate", "--tree-size", "100000"], "--tree-size: expected at most 2000 nodes"),
        (["simulate", "--tree-size", "0"], "--tree-size: expected an integer >= 1, got 0"),
        (["simulate", "--obstacle-speed", "nan"], "--obstacle-speed: expected a finite number >= 0"),
        (["simulate", "--obstacle-speed", "1e308"], "--obstacle-speed: expected at most 50 m/s"),
        (["simulate", "--obstacles", "-3"], "--obstacles: expected an integer >= 0, got -3"),
        (["simulate", "--clock", "gps"], "--clock: expected one of 'sim', 'wall', got 'gps'"),
        (["simulate", "--planner", "teleport"], "--planner: expected one of"),
        (["simulate", "--bogus"], "--bogus: expected an argument of `kinoplan simulate --help`"),
        (["bench", "--episodes", "1000000"], "--episodes: expected an integer in [1, 1000], got 1000000"),
        (["bench", "nonsense"], "suite: expected one of"),
        (["bench", "--planners", "kinoplan,teleport"], "--planners: expected comma-separated names of"),
        (["bench", "--planners", ","], "--planners: expected comma-separated names of"),
        (["bench", "steering", "--planners", "kinoplan"], "--planners: expected only with the online suite"),
        (["bench", "phases", "--rounds", "0"], "--rounds: expected an integer in [1, 20], got 0"),
        (["bench", "planner", "--rounds", "21"], "--rounds: expected an integer in [1, 20], got 21"),
        (["bench", "online", "--rounds", "3"], "--rounds: expected only with the planner or phases suite"),
        (["demo", "--preset", "fast"], "--preset: expected one of 'product', 'paper', got 'fast'"),
        (["bench", "--scheduler", "localhost:8786"], "--scheduler: expected a Dask address tcp://HOST:PORT"),
        (["bench", "--scheduler", "tcp://h:99999"], "--scheduler: expected a Dask address tcp://HOST:PORT"),
        (["sweep", "--config", "/dev/zero"], "--config: expected a regular TOML file, got a special file"),
        (["sweep", "--config", "/dev/zero", "--workers", "100000"], "--workers: expected an integer in [1, 1024]"),
        (["sweep"], "the following arguments are required: --config"),
    ],
)
def test_bad_flags_give_one_line(tmp_path, args, match):
    code, err = _run([*args, "--out", str(tmp_path / "o")])
    assert code == 2 and match in err and err.count("\n") == 1, err
    assert err.startswith(f"kinoplan {args[0]}: ")


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["ros-sim", "--obstacle-speed", "1e308"], "--obstacle-speed: expected at most 50 m/s"),
        (["ros", "--config", "/dev/zero"], "--config: expected a regular TOML file, got a special file"),
    ],
)
def test_ros_commands_check_their_arguments_first(args, match):
    code, err = _run(args)
    assert code == 2 and match in err and err.count("\n") == 1, err


def test_sweep_output_from_the_file_is_checked_before_any_work(tmp_path):
    docs = Path(__file__).resolve().parents[2] / "docs" / "sweep.toml"
    (tmp_path / "afile").write_text("x")
    text = re.sub(r"(?m)^output *=.*$", f"output = {str(tmp_path / 'afile')!r}", docs.read_text())
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(text)
    code, err = _run(["sweep", "--config", str(cfg)])
    assert code == 2 and err.startswith("kinoplan sweep: [sweep] output: expected a directory") and err.count("\n") == 1


def test_good_arguments_reach_the_work(tmp_path):
    for command in COMMANDS:
        assert _run([command, "--out", str(tmp_path / command)])[0] == "ran"


# -- end to end, as a user runs it ----------------------------------------------------------


def test_subprocess_refusals_are_one_line_and_write_nothing(tmp_path):
    (tmp_path / "afile").write_text("x")
    for args in (["simulate", "--seed", "-1"], ["simulate", "--config", "/dev/zero"], ["demo", "--out", "afile/x"]):
        out = _kinoplan(*args, cwd=tmp_path)
        assert out.returncode == 2, out.stderr
        assert out.stderr.count("\n") == 1 and "Traceback" not in out.stderr
        assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_config_clock_holds_end_to_end(tmp_path):
    """C1's reproducer: `[online] clock = "wall"` is what the episode reports."""
    cfg = tmp_path / "c.toml"
    cfg.write_text('[online]\nclock = "wall"\nmax_time = 0.3\n[sim]\nn_obstacles = 1\n')
    # Plain Python kernels: a wall-clock episode must not wait for a compiler on a cold cache.
    out = _kinoplan("simulate", "--config", str(cfg), "--out", str(tmp_path / "o"), env={"KINOPLAN_JIT": "0"})
    assert out.returncode == 0, out.stderr[-2000:]
    assert json.loads((tmp_path / "o" / "metrics.json").read_text())["clock"] == "wall"


def test_simulate_help_documents_memory_and_caps():
    out = _kinoplan("simulate", "--help")
    assert out.returncode == 0
    text = " ".join(out.stdout.split())
    assert "per-tick log" in text and "grows with the episode's length" in text
    assert "capped at 2000 nodes" in text and "the flag wins" in text


# -- fuzz ------------------------------------------------------------------------------------

_tokens = st.sampled_from(
    [
        "simulate", "demo", "bench", "reproduce", "--seed", "--obstacles", "--obstacle-speed", "--tree-size",
        "--clock", "--planner", "--config", "--out", "--quick", "--episodes", "--no-animation", "sim", "wall",
        "kinoplan", "sampling", "online", "soak", "steering", "0", "1", "-1", "1e308", "nan", "inf", "-0",
        "2001", "10000000000000000000000", "/dev/zero", "/proc/x", "/", "", "--", "-h", "=", "\x00", "é",
        "--planners", "--preset", "paper", "product", "orca-world", "soak-drive", "kinoplan,direct", ",",
        "sweep", "--scheduler", "tcp://127.0.0.1:1", "--workers", "--no-plots", "docs/sweep.toml",
    ]
)  # fmt: skip


@fuzz(300)
@given(argv=st.lists(st.one_of(_tokens, st.text(max_size=6)), max_size=7))
def test_fuzz_argv_never_tracebacks(argv):
    """Any command line: help (0), the work (reached only when every check passed), or exit
    code 2 with one line; never an exception."""
    os.environ.setdefault("KINOPLAN_JIT", "1")
    if any(a in ("-h", "--help") for a in argv) or "warmup" in argv:
        return  # help prints many lines by design; warmup starts a compiler process
    code, err = _run(argv)
    assert code in (0, 2, "ran"), (code, err)
    if code == 2:
        assert err.count("\n") == 1 and err.startswith("kinoplan"), err


def test_summary_line_reads_missing_metrics_as_na():
    """A wall-clock episode shorter than its first plan has no plan times: the summary used
    to raise TypeError after the whole episode had run (found by the end-to-end test)."""
    from kinoplan.experiments.episode import summary_line

    m = {
        "reached_goal": False,
        "time_to_goal": None,
        "collisions": 0,
        "min_clearance": 1.5,
        "replans": 0,
        "plan_time_ms": {"median": None, "p99": None},
        "control_lateness_ms": {"median": 0.1, "p99": 0.2},
    }
    line = summary_line(m)
    assert "plan_time_ms median=n/a p99=n/a" in line and "time_to_goal=n/a" in line and "\n" not in line
