"""Settings of a command-line episode: a TOML file and flags resolved into config dataclasses.

``kinoplan simulate --config FILE.toml`` reads the sections ``[planner]``, ``[tracker]``,
``[sim]`` and ``[online]`` into :class:`~kinoplan.planning.PlannerConfig`,
:class:`~kinoplan.tracking.TrackerConfig`, :class:`~kinoplan.sim.SimConfig` and
:class:`~kinoplan.online.OnlineConfig`. Three rules, in this order:

1. The base is the paper's experiment: :func:`kinoplan.sim.paper_config` for ``[sim]``
   and the defaults of :class:`OnlineConfig` (with its paper planner and look-ahead
   tracker) for the others.
2. A section overrides only the keys it names; every other key keeps the base value
   (a no-op ``[sim] velocity_noise = 0.0`` changes nothing).
3. A flag (``--tree-size``, ``--obstacles``, ``--obstacle-speed``, ``--clock``) overrides
   the file when it is given; a value in the file holds when it is not.

Everything is checked before any work: the file must be a regular UTF-8 file of at most
:data:`MAX_CONFIG_BYTES`, valid TOML with known sections and keys of the right kinds, and
the resolved values must be accepted by the dataclasses and within the caps below. A
problem raises :class:`~kinoplan.InvalidInputError` naming the file, section and key.
"""

from __future__ import annotations

import dataclasses
import math
import os
import stat
import tomllib
from pathlib import Path
from typing import Any

from ..errors import InvalidInputError
from ..online.config import OnlineConfig
from ..planning.config import PlannerConfig
from ..sim import paper_config
from ..sim.config import SimConfig
from ..tracking.pi_tracker import TrackerConfig

__all__ = [
    "MAX_CONFIG_BYTES",
    "MAX_OBSTACLE_SPEED",
    "MAX_TREE_SIZE",
    "SECTIONS",
    "Settings",
    "load",
    "read_config",
    "resolve",
]

#: Largest ``--config`` file read [bytes]. A settings file is a few hundred bytes; the cap
#: keeps ``--config /dev/zero`` or a mistyped path to a data file from eating memory.
MAX_CONFIG_BYTES = 1 << 20

#: Largest tree size a command-line episode accepts. On the sim clock a plan is never cut
#: by time, and the cost of a plan grows about quadratically with the tree: on the 2-core
#: CI machine 1000 nodes take ~0.03 s, 2000 ~0.17 s, 8000 ~2 s per plan, and a no-solution
#: cycle retries with ``retry_effort`` (4x) the nodes. 2000 keeps a 40 s episode (120
#: plans) within a few minutes; 100 000 would take hours. The library (``kp.plan``)
#: accepts any size.
MAX_TREE_SIZE = 2000

#: Largest obstacle speed a command-line episode accepts [m/s]. MSL robots drive at most
#: ~4 m/s; beyond ~50 m/s an obstacle crosses the field in a fraction of a second and the
#: simulator's 60 Hz integration, let alone a 3 Hz plan, means nothing.
MAX_OBSTACLE_SPEED = 50.0

SECTIONS: dict[str, type] = {
    "planner": PlannerConfig,
    "tracker": TrackerConfig,
    "sim": SimConfig,
    "online": OnlineConfig,
}

# [online] holds the planner and tracker as their own sections, not as nested tables.
_NESTED = {"planner", "tracker"}


@dataclasses.dataclass(frozen=True, kw_only=True)
class Settings:
    """Resolved settings of one episode.

    Attributes
    ----------
    planner, tracker, sim, online : PlannerConfig, TrackerConfig, SimConfig, OnlineConfig
        ``online.planner is planner`` and ``online.tracker is tracker``.
    """

    planner: PlannerConfig
    tracker: TrackerConfig
    sim: SimConfig
    online: OnlineConfig

    def sections(self) -> dict[str, Any]:
        """``{"planner": ..., "tracker": ..., "sim": ..., "online": ...}`` for
        :func:`kinoplan.experiments.episode.episode`."""
        return {"planner": self.planner, "tracker": self.tracker, "sim": self.sim, "online": self.online}


def _read_bytes(path: Path, name: str) -> bytes:
    """The file's bytes: a regular file of at most MAX_CONFIG_BYTES (checked before reading)."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InvalidInputError(f"{name}: expected a TOML file, got a missing path {str(path)!r}") from None
    except OSError as exc:
        raise InvalidInputError(f"{name}: expected a readable TOML file, got {str(path)!r} ({exc.strerror})") from None
    except ValueError as exc:  # e.g. an embedded NUL (possible from Python, not from a shell)
        raise InvalidInputError(f"{name}: expected a file path, got {str(path)!r} ({exc})") from None
    if stat.S_ISDIR(st.st_mode):
        raise InvalidInputError(f"{name}: expected a TOML file, got a directory {str(path)!r}")
    if not stat.S_ISREG(st.st_mode):
        raise InvalidInputError(f"{name}: expected a regular TOML file, got a special file {str(path)!r}")
    if st.st_size > MAX_CONFIG_BYTES:
        raise InvalidInputError(
            f"{name}: expected a TOML file of at most {MAX_CONFIG_BYTES} bytes, got {st.st_size} bytes in {str(path)!r}"
        )
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_CONFIG_BYTES + 1)  # bounded even if the file grows meanwhile
    except OSError as exc:
        raise InvalidInputError(f"{name}: expected a readable TOML file, got {str(path)!r} ({exc.strerror})") from None
    if len(data) > MAX_CONFIG_BYTES:
        raise InvalidInputError(f"{name}: expected a TOML file of at most {MAX_CONFIG_BYTES} bytes, got more")
    return data


def _kind(value: Any) -> str:
    kinds = {dict: "a table", list: "an array", str: "a string", bool: "a boolean"}
    return kinds.get(type(value), type(value).__name__)


def read_config(path: str | os.PathLike | None, *, name: str = "--config") -> dict[str, dict[str, Any]]:
    """Read and check a settings file: ``{section: {key: value}}`` with only the keys given.

    Parameters
    ----------
    path : path-like or None
        The TOML file; ``None`` gives ``{}``.
    name : str
        How error messages name the argument.

    Raises
    ------
    InvalidInputError
        For a missing, special (``/dev/zero``), oversized or non-UTF-8 file, invalid TOML,
        an unknown section or key, or a section that is not a table (``planner = 5``).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "c.toml"
    >>> _ = f.write_text("[planner]\\ntree_size = 150\\n")
    >>> read_config(f)
    {'planner': {'tree_size': 150}}
    """
    if path is None:
        return {}
    path = Path(path)
    data = _read_bytes(path, name)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InvalidInputError(
            f"{name}: expected a UTF-8 text file, got byte {data[exc.start]:#04x} at offset {exc.start} "
            f"in {str(path)!r}"
        ) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInputError(f"{name}: expected valid TOML, got an error: {exc}") from None
    unknown = sorted(set(doc) - set(SECTIONS))
    if unknown:
        raise InvalidInputError(f"{name}: unknown sections {unknown}; expected some of {sorted(SECTIONS)}")
    tables: dict[str, dict[str, Any]] = {}
    for section, table in doc.items():
        if not isinstance(table, dict):
            raise InvalidInputError(
                f"{name}: [{section}]: expected a table of settings ([{section}] then key = value lines), "
                f"got {_kind(table)} {table!r:.60}"
            )
        names = {f.name for f in dataclasses.fields(SECTIONS[section])}
        if section == "online":
            names -= _NESTED
        unknown = sorted(set(table) - names)
        if unknown:
            nested = section == "online" and set(unknown) & _NESTED
            hint = "; use the [planner] and [tracker] sections" if nested else ""
            raise InvalidInputError(
                f"{name}: [{section}]: unknown keys {unknown}; expected some of {sorted(names)}{hint}"
            )
        for key, value in table.items():
            if isinstance(value, dict):
                raise InvalidInputError(f"{name}: [{section}] {key}: expected a value, got a table")
        # TOML arrays become tuples (the dataclasses hold tuples, e.g. SimConfig.behaviours).
        tables[section] = {k: tuple(v) if isinstance(v, list) else v for k, v in table.items()}
    return tables


def _replace(base, table: dict[str, Any], section: str, name: str):
    try:
        return dataclasses.replace(base, **table)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{name}: [{section}] {exc}") from None
    except (TypeError, ValueError) as exc:  # a dataclass check that is not ours yet
        raise InvalidInputError(f"{name}: [{section}]: expected valid settings, got {exc}") from None


def resolve(
    tables: dict[str, dict[str, Any]] | None = None,
    *,
    tree_size: int | None = None,
    n_obstacles: int | None = None,
    obstacle_speed: float | None = None,
    clock: str | None = None,
    name: str = "--config",
) -> Settings:
    """Resolve file tables (from :func:`read_config`) and flags into :class:`Settings`.

    A flag given as ``None`` is "not given": the file's value, else the paper's, holds.
    The tree size and obstacle speed are checked against :data:`MAX_TREE_SIZE` and
    :data:`MAX_OBSTACLE_SPEED` wherever they came from.

    Examples
    --------
    >>> resolve({"planner": {"tree_size": 150}}).planner.tree_size
    150
    >>> resolve({"planner": {"tree_size": 150}}, tree_size=40).planner.tree_size
    40
    >>> s = resolve({"sim": {"velocity_noise": 0.0}})
    >>> s.sim == resolve().sim   # a section overrides only what it names
    True
    """
    tables = dict(tables or {})
    base = OnlineConfig()
    planner = _replace(base.planner, tables.get("planner", {}), "planner", name)
    tracker = _replace(base.tracker, tables.get("tracker", {}), "tracker", name)
    sim = _replace(paper_config(), tables.get("sim", {}), "sim", name)
    online = _replace(base, tables.get("online", {}), "online", name)
    if tree_size is not None:
        planner = _replace(planner, {"tree_size": tree_size}, "planner", "--tree-size")
    flags = {"n_obstacles": n_obstacles, "obstacle_max_speed": obstacle_speed}
    flags = {k: v for k, v in flags.items() if v is not None}
    if flags:
        sim = _replace(sim, flags, "sim", "--obstacles/--obstacle-speed")
    if clock is not None:
        online = _replace(online, {"clock": clock}, "online", "--clock")
    online = dataclasses.replace(online, planner=planner, tracker=tracker)
    if planner.tree_size > MAX_TREE_SIZE:
        where = "--tree-size" if tree_size is not None else f"{name}: [planner] tree_size"
        raise InvalidInputError(
            f"{where}: expected at most {MAX_TREE_SIZE} nodes on the command line (a plan's cost grows about "
            f"quadratically with the tree and the sim clock never cuts it short), got {planner.tree_size}"
        )
    if not sim.obstacle_max_speed <= MAX_OBSTACLE_SPEED:
        where = "--obstacle-speed" if obstacle_speed is not None else f"{name}: [sim] obstacle_max_speed"
        raise InvalidInputError(f"{where}: expected at most {MAX_OBSTACLE_SPEED:g} m/s, got {sim.obstacle_max_speed!r}")
    if not math.isfinite(online.max_time):  # pragma: no cover - OnlineConfig refuses it already
        raise InvalidInputError(f"{name}: [online] max_time: expected a finite time, got {online.max_time!r}")
    return Settings(planner=planner, tracker=tracker, sim=sim, online=online)


def load(path: str | os.PathLike | None = None, **flags: Any) -> Settings:
    """:func:`resolve` applied to :func:`read_config` of ``path``."""
    return resolve(read_config(path), **flags)
