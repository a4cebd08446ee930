"""Command-line settings (kinoplan.experiments.settings): issue 10's C1, C2, C5, C7 and the
TOML checks, with fuzzing of the file reader and the resolver."""

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import kinoplan as kp
from fuzzing import fuzz
from kinoplan.experiments import settings
from kinoplan.experiments.episode import episode
from kinoplan.online.config import OnlineConfig
from kinoplan.sim import paper_config

README = (Path(__file__).resolve().parents[2] / "README.md").read_text()


def _write(tmp_path, text, name="c.toml"):
    path = tmp_path / name
    path.write_text(text) if isinstance(text, str) else path.write_bytes(text)
    return path


# -- C1: a file value holds unless its flag is given; the flag wins then --------------------

CASES = [
    # (file text, flag keyword, flag value, getter, file value, default)
    ("[planner]\ntree_size = 150\n", "tree_size", 40, lambda s: s.planner.tree_size, 150),
    ("[sim]\nn_obstacles = 3\n", "n_obstacles", 5, lambda s: s.sim.n_obstacles, 3),
    ("[sim]\nobstacle_max_speed = 0.5\n", "obstacle_speed", 2.0, lambda s: s.sim.obstacle_max_speed, 0.5),
    ('[online]\nclock = "wall"\n', "clock", "sim", lambda s: s.online.clock, "wall"),
]


@pytest.mark.parametrize(("text", "flag", "flag_value", "get", "file_value"), CASES)
def test_file_value_holds_unless_the_flag_is_given(tmp_path, text, flag, flag_value, get, file_value):
    path = _write(tmp_path, text)
    assert get(settings.load(path)) == file_value  # the flag's default no longer replaces it
    assert get(settings.load(path, **{flag: flag_value})) == flag_value
    assert get(settings.load(None, **{flag: flag_value})) == flag_value


def test_tree_size_reaches_the_online_planner(tmp_path):
    s = settings.load(_write(tmp_path, "[planner]\ntree_size = 150\n"))
    assert s.online.planner.tree_size == 150 and s.online.planner is s.planner


def test_readme_config_example_takes_effect(tmp_path):
    block = re.search(r"```toml\n(.*?)```", README, flags=re.S).group(1)
    s = settings.load(_write(tmp_path, block))
    assert s.planner.tree_size == 150 and s.planner.goal_bias == 0.1
    assert s.online.safety_margin == 0.15 and s.online.uncertainty_growth == 0.3


def test_simulate_hands_resolved_settings_to_the_episode(tmp_path, monkeypatch, capsys):
    """The command line passes the file's values through (C1's reproducer: clock = "wall")."""
    import kinoplan.experiments.episode as ep
    from kinoplan.cli import main

    seen = {}

    def fake_episode(**kwargs):
        seen.update(kwargs)
        raise SystemExit(0)

    monkeypatch.setattr(ep, "episode", fake_episode)
    cfg = _write(tmp_path, '[online]\nclock = "wall"\n[planner]\ntree_size = 150\n[sim]\nn_obstacles = 3\n')
    with pytest.raises(SystemExit):
        main(["simulate", "--config", str(cfg), "--out", str(tmp_path / "o")])
    sections = seen["sections"]
    assert sections["online"].clock == "wall"
    assert sections["planner"].tree_size == 150 and sections["online"].planner.tree_size == 150
    assert sections["sim"].n_obstacles == 3 and sections["sim"].obstacle_max_speed == 1.5
    seen.clear()
    with pytest.raises(SystemExit):
        main(["simulate", "--config", str(cfg), "--clock", "sim", "--tree-size", "30", "--out", str(tmp_path / "o")])
    assert seen["sections"]["online"].clock == "sim" and seen["sections"]["planner"].tree_size == 30


# -- C2: a section overrides only the keys it names ---------------------------------------


def test_noop_sim_section_keeps_the_paper_scenario():
    s = settings.resolve({"sim": {"velocity_noise": 0.0}})
    assert s.sim == paper_config()
    assert s.sim.behaviours == paper_config().behaviours


def test_sim_section_overrides_only_its_keys():
    s = settings.resolve({"sim": {"obstacle_radius": 0.3}})
    assert s.sim == dataclasses.replace(paper_config(), obstacle_radius=0.3)


def test_tracker_and_online_sections_override_only_their_keys():
    """A [tracker] section naming only max_speed keeps the online tracker's 75 ms look-ahead
    (it used to start from TrackerConfig(), whose look-ahead is 0)."""
    base = OnlineConfig()
    s = settings.resolve({"tracker": {"max_speed": 2.5}})
    assert s.tracker == dataclasses.replace(base.tracker, max_speed=2.5)
    assert s.tracker.feedforward_lookahead == base.tracker.feedforward_lookahead > 0.0
    s = settings.resolve({"online": {"safety_margin": 0.2}})
    assert s.online == dataclasses.replace(base, safety_margin=0.2)


def test_noop_sim_section_gives_the_same_episode():
    """Seed 0 with a no-op [sim] section must be the same episode (was 11.37 s vs 9.88 s)."""
    short = {"max_time": 2.0}
    plain = settings.resolve({"online": short})
    noop = settings.resolve({"online": short, "sim": {"velocity_noise": 0.0}})
    a = episode(seed=0, sections=plain.sections()).metrics
    b = episode(seed=0, sections=noop.sections()).metrics
    for key in ("path_length", "final_distance_to_goal", "min_clearance", "replans"):
        assert a[key] == b[key], key


# -- C5 and the TOML checks -------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda d: d, "expected a TOML file, got a directory"),
        (lambda d: Path("/dev/zero"), "expected a regular TOML file, got a special file"),
        (lambda d: d / "missing.toml", "got a missing path"),
        (lambda d: _write(d, b"\xff\xfe[planner]\n"), "expected a UTF-8 text file, got byte 0xff"),
        (lambda d: _write(d, "[planner\n"), "expected valid TOML"),
        (lambda d: _write(d, "planner = 5\n"), r"\[planner\]: expected a table of settings"),
        (lambda d: _write(d, 'sim = "x"\n'), r"\[sim\]: expected a table of settings"),
        (lambda d: _write(d, "[physics]\n"), r"unknown sections \['physics'\]"),
        (lambda d: _write(d, "[planner]\ntree_sise = 3\n"), r"unknown keys \['tree_sise'\]"),
        (lambda d: _write(d, "[online.planner]\ntree_size = 3\n"), r"use the \[planner\] and \[tracker\] sections"),
        (lambda d: _write(d, "[planner]\ntree_size = { a = 1 }\n"), r"\[planner\] tree_size: expected a value"),
        (lambda d: _write(d, '[planner]\ntree_size = "150"\n'), r"\[planner\] tree_size: expected an integer"),
        (lambda d: _write(d, "[planner]\ntree_size = 1.5\n"), r"\[planner\] tree_size: expected an integer"),
        (lambda d: _write(d, '[planner]\ngoal_bias = "0.1"\n'), r"\[planner\] goal_bias: expected"),
        (lambda d: _write(d, '[online]\nclock = "gps"\n'), r"\[online\] clock: expected"),
        (lambda d: _write(d, "[sim]\nn_obstacles = -1\n"), r"\[sim\] n_obstacles: expected"),
    ],
)
def test_bad_files_are_refused_by_name(tmp_path, make, match):
    with pytest.raises(kp.InvalidInputError, match=rf"^--config: .*{match}"):
        settings.load(make(tmp_path))


def test_oversized_file_is_refused_before_reading(tmp_path):
    path = tmp_path / "big.toml"
    with open(path, "wb") as fh:
        fh.truncate(settings.MAX_CONFIG_BYTES + 1)  # sparse: no memory or disk spent
    with pytest.raises(kp.InvalidInputError, match=r"at most 1048576 bytes, got 1048577"):
        settings.read_config(path)


# -- C7: the tree-size cap -------------------------------------------------------------------


def test_tree_size_cap_applies_to_flag_and_file(tmp_path):
    with pytest.raises(kp.InvalidInputError, match=r"^--tree-size: expected at most 2000 nodes"):
        settings.resolve(tree_size=100_000)
    with pytest.raises(kp.InvalidInputError, match=r"^--config: \[planner\] tree_size: expected at most 2000"):
        settings.load(_write(tmp_path, "[planner]\ntree_size = 100000\n"))
    assert settings.resolve(tree_size=settings.MAX_TREE_SIZE).planner.tree_size == settings.MAX_TREE_SIZE


def test_obstacle_speed_cap(tmp_path):
    with pytest.raises(kp.InvalidInputError, match=r"^--obstacle-speed: expected at most 50 m/s"):
        settings.resolve(obstacle_speed=1e308)
    with pytest.raises(kp.InvalidInputError, match=r"\[sim\] obstacle_max_speed: expected at most"):
        settings.load(_write(tmp_path, "[sim]\nobstacle_max_speed = 1e308\n"))


# -- fuzz ------------------------------------------------------------------------------------

_values = st.one_of(
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
    st.booleans(),
    st.lists(st.integers(0, 3), max_size=3).map(tuple),
    st.sampled_from(["cross", "wander", "chase", "sim", "wall", "pursuit", "constant"]),
)


def _section_tables():
    def table(cls, drop=()):
        names = sorted({f.name for f in dataclasses.fields(cls)} - set(drop))
        return st.dictionaries(st.sampled_from(names), _values, max_size=3)

    return st.fixed_dictionaries(
        {},
        optional={
            "planner": table(settings.SECTIONS["planner"]),
            "tracker": table(settings.SECTIONS["tracker"]),
            "sim": table(settings.SECTIONS["sim"]),
            "online": table(settings.SECTIONS["online"], drop=("planner", "tracker")),
        },
    )


@fuzz(300)
@given(tables=_section_tables())
def test_fuzz_resolve_refuses_by_name_or_resolves(tables):
    """Any values under known keys: resolved settings, or InvalidInputError naming the key."""
    try:
        s = settings.resolve(tables)
    except kp.InvalidInputError as exc:
        assert str(exc).startswith("--config: [")
        return
    assert s.online.planner is s.planner and s.online.tracker is s.tracker
    assert s.planner.tree_size <= settings.MAX_TREE_SIZE


@fuzz(200)
@given(data=st.one_of(st.binary(max_size=200), st.text(max_size=200).map(str.encode)))
def test_fuzz_read_config_on_any_bytes(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("cfg") / "c.toml"
    path.write_bytes(data)
    try:
        tables = settings.read_config(path)
    except kp.InvalidInputError as exc:
        assert (str(exc).startswith("--config: ") and "\n" not in str(exc).strip()) or "TOML" in str(exc)
        return
    assert set(tables) <= set(settings.SECTIONS)
    assert all(isinstance(t, dict) for t in tables.values())


def test_resolved_settings_are_plain_dataclasses():
    s = settings.resolve()
    assert isinstance(s.planner, kp.PlannerConfig)
    assert np.isfinite(s.online.max_time)
