"""``kinoplan sweep --config sweep.toml``: seeded episodes over a grid of settings, at scale.

A sweep is a set of *settings* (a planner label plus overrides of the ``[planner]``,
``[online]``, ``[sim]`` and ``[tracker]`` dataclasses) times a range of seeds. Every
(settings, seed) pair is one episode of the paper's corner-to-corner crossing
(:func:`kinoplan.experiments.episode.episode`) and one row of the results file: the
settings, the seed and every metric, flattened (``plan_time_ms.median``, ...).

The sweep file::

    [sweep]
    seeds = { start = 0, count = 100 }   # or a list: [3, 7, 11]
    planner = "kinoplan"                 # or a list of labels: ["kinoplan", "sampling"]
    preset = "default"                   # OnlineConfig(); "paper": OnlineConfig.paper(); or both
    output = "out/sweep"                 # folder for rows, summary and plots
    format = "csv"                       # or "jsonl"

    [online]                             # optional base values, as in `simulate --config`
    max_time = 20.0

    [grid]                               # every combination (a Cartesian product) ...
    "planner.tree_size" = [75, 150]
    "online.f_plan" = [3, 10]

    [[list]]                             # ... times each of these points (optional)
    "sim.obstacle_max_speed" = 1.0
    [[list]]
    "sim.obstacle_max_speed" = 2.0

Unknown sections, keys or settings are refused with :class:`~kinoplan.InvalidInputError`
naming them, before any episode runs; so is every setting value its dataclass refuses.

Results are written as the run goes, one flushed line per episode, by the driver alone
(workers only return rows). CSV is the default because it costs nothing to install and
is read by every tool (pandas, polars, DuckDB, a spreadsheet); JSON lines keep nested
values as written. Parquet was left out on purpose: it needs pyarrow, a ~100+ MB
install, for files that stay small (a 10 000-episode sweep is ~4 MB of CSV);
``pandas.read_csv(...).to_parquet(...)`` converts one when needed.

Resuming: each row is keyed by a hash of its settings plus its seed. Running the same
command again reads the file, drops a line cut off by a kill, and runs only the
episodes whose keys are missing; a result whose key is already in the file is never
written twice (a rerun after a lost worker, say). At the end it writes ``summary.md``,
``summary.json`` and ``sweep.png``: contact rate (Wilson 95 % interval) and median time
to goal (bootstrap 95 % interval) against each swept setting.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import itertools
import json
import math
import os
import sys
import time
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any, TypeGuard

import numpy as np

from .._validation import describe
from ..errors import InvalidInputError
from ..online.config import OnlineConfig
from ..planning.config import PlannerConfig
from ..sim import paper_config
from ..sim.config import SimConfig
from ..tracking.pi_tracker import TrackerConfig
from .bench_online import PLANNER_NAMES, VARIANTS
from .bench_online import _warm as warm_planner
from .episode import episode
from .executors import Executor, make_executor, worker_name
from .settings import _read_bytes
from .stats import bootstrap_median_ci, wilson

__all__ = [
    "ROW_FORMATS",
    "TIMING_COLUMNS",
    "RowStore",
    "SweepConfig",
    "episode_metrics",
    "is_timing",
    "load_sweep",
    "parse_sweep",
    "row_key",
    "run",
    "run_one",
    "summarise",
]

ROW_FORMATS = ("csv", "jsonl")
#: Columns that measure the machine, not the episode: they differ between runs of one
#: seed and are left out when rows are compared across executors. Beside these, every
#: metric in milliseconds (a name part ending in ``_ms``: plan time, lateness, update
#: time) is wall-clock time; see :func:`is_timing`.
TIMING_COLUMNS = ("elapsed_s", "worker")
#: Sections whose dataclass fields can be set or swept; ``planner`` is the planner label.
_SECTION_NAMES = ("planner", "online", "sim", "tracker")
#: Base online settings: ``OnlineConfig()`` (kinoplan's defaults) or ``OnlineConfig.paper()``.
_PRESETS = ("default", "paper")
#: Settings that cannot be swept, and why.
_REFUSED = {
    "online.clock": "sweeps run on the simulated clock, which makes each episode a function of its seed",
    "online.planner": "set the planner's fields as planner.<field>",
    "online.tracker": "set the tracker's fields as tracker.<field>",
}
#: Columns that are always text (a hash of digits only must not be read back as a number).
_TEXT_COLUMNS = frozenset({"key", "settings_hash", "planner", "preset", "worker"})


# --------------------------------------------------------------------------- settings


def _section_classes() -> dict[str, Any]:
    return {"planner": PlannerConfig, "online": OnlineConfig, "sim": SimConfig, "tracker": TrackerConfig}


def _check_setting_names(names: Iterable[str], where: str) -> None:
    classes = _section_classes()
    unknown, refused = [], []
    for name in names:
        section, _, field = name.partition(".")
        if name in _REFUSED:
            refused.append(f"{name} ({_REFUSED[name]})")
        elif section not in classes or field not in {f.name for f in dataclasses.fields(classes[section])}:
            unknown.append(name)
    if unknown:
        raise InvalidInputError(
            f"{where}: unknown settings {sorted(unknown)}; expected keys 'section.field' with section one of "
            f"{list(_SECTION_NAMES)} and field one of that dataclass's fields"
        )
    if refused:
        raise InvalidInputError(f"{where}: settings that cannot be swept: {refused}")


def _flat_table(table: dict, where: str, prefix: str = "") -> dict[str, Any]:
    """``{"planner": {"tree_size": 3}}`` and ``{"planner.tree_size": 3}`` alike -> dotted keys."""
    if not isinstance(table, dict):
        raise InvalidInputError(f"{where}: expected a table of settings, got {describe(table)}")
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flat_table(value, where, prefix=name + "."))
        else:
            out[name] = value
    return out


def _configs(settings: dict[str, Any]) -> dict[str, Any]:
    """The dataclasses one settings dict stands for: what :func:`episode_metrics` runs.

    Base values are those of the preset (``OnlineConfig()`` or ``OnlineConfig.paper()``)
    and the paper's scenario; a row label of ``bench online`` adds its online overrides
    (``kinoplan-cv``: constant-velocity prediction; ``paper`` means the paper preset),
    and explicit settings win over both.
    """
    classes = _section_classes()
    label = settings["planner"]
    backend, variant = VARIANTS.get(label, (label, {}))
    preset = settings.get("preset", "default")
    if variant == "paper":  # a row label that stands for the paper's settings
        preset, variant = "paper", {}
    parts: dict[str, dict] = {name: {} for name in _SECTION_NAMES}
    parts["online"].update(variant)
    for name, value in settings.items():
        if name not in ("planner", "preset"):
            section, _, field = name.partition(".")
            parts[section][field] = tuple(value) if isinstance(value, list) else value

    def build(section, make):
        try:
            return make(**parts[section])
        except TypeError as exc:  # a value of the wrong kind the dataclass did not check
            raise InvalidInputError(f"{section}: {exc}") from None

    online = build("online", classes["online"].paper if preset == "paper" else classes["online"])
    out = {
        "backend": backend,
        "online": online,
        # The planner's settings live in OnlineConfig (they differ between presets).
        "planner": build("planner", lambda **kw: dataclasses.replace(online.planner, **kw)),
        "sim": build("sim", lambda **kw: dataclasses.replace(paper_config(), **kw)),
    }
    if parts["tracker"]:
        out["tracker"] = build("tracker", lambda **kw: dataclasses.replace(online.tracker, **kw))
    return out


def episode_metrics(settings: dict[str, Any], seed: int) -> dict:
    """Run one episode for ``settings`` and ``seed``; its metrics dict.

    The one place the sweep meets the episode: adapting to a new episode signature is
    an edit here. ``episode()`` takes the obstacle count and speed as its own arguments
    (they override its ``[sim]`` section), so they are passed that way.
    """
    cfg = _configs(settings)
    sections = {name: cfg[name] for name in ("planner", "online", "sim", "tracker") if name in cfg}
    result = episode(
        seed=seed,
        planner=cfg["backend"],
        n_obstacles=cfg["sim"].n_obstacles,
        obstacle_speed=cfg["sim"].obstacle_max_speed,
        sections=sections,
    )
    return result.metrics


def is_timing(column: str) -> bool:
    """Whether a row column measures the machine (wall-clock ms, the worker, its wall time).

    >>> is_timing("plan_time_ms.median"), is_timing("time_to_goal")
    (True, False)
    """
    return column in TIMING_COLUMNS or any(part.endswith("_ms") for part in column.split("."))


def settings_hash(settings: dict[str, Any]) -> str:
    """12 hex digits of SHA-256 over the settings' canonical JSON (key order ignored)."""
    text = json.dumps(settings, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def row_key(settings: dict[str, Any], seed: int) -> str:
    """The key that identifies one episode's row: settings hash and seed."""
    return f"{settings_hash(settings)}-{seed}"


def _flatten_metrics(metrics: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten_metrics(value, name + "."))
        elif isinstance(value, np.generic):
            out[name] = value.item()
        elif isinstance(value, list | tuple | np.ndarray):
            out[name] = json.dumps(np.asarray(value).tolist() if isinstance(value, np.ndarray) else list(value))
        else:
            out[name] = value
    return out


def run_one(settings: dict[str, Any], seed: int) -> dict[str, Any]:
    """One sweep row: key, settings hash, seed, the settings, every metric (flattened),
    then the worker (``host:pid``) and the episode's wall time ``elapsed_s`` [s].

    A metric whose name is also a settings column (the back end's ``planner`` name) is
    kept as ``<name>_metric``.
    """
    start = time.perf_counter()
    metrics = _flatten_metrics(episode_metrics(settings, seed))
    row: dict[str, Any] = {"key": row_key(settings, seed), "settings_hash": settings_hash(settings), "seed": seed}
    row.update(settings)
    for name, value in metrics.items():
        row[f"{name}_metric" if name in row else name] = value
    row["worker"] = worker_name()
    row["elapsed_s"] = time.perf_counter() - start
    return row


def _warm() -> None:
    warm_planner()


# --------------------------------------------------------------------------- the sweep file


@dataclasses.dataclass(frozen=True, kw_only=True)
class SweepConfig:
    """A parsed sweep file.

    Attributes
    ----------
    seeds : tuple of int
        Seeds, run for every settings point.
    points : tuple of dict
        Every settings point: ``{"planner": label, "preset": name, "section.field":
        value, ...}``, the base sections merged with one grid combination and one list
        entry.
    swept : tuple of str
        Settings that take more than one value across ``points`` (``planner`` included).
    output : Path
        Folder of ``rows.csv`` (or ``rows.jsonl``), ``summary.*`` and ``sweep.png``.
    format : {"csv", "jsonl"}
    """

    seeds: tuple[int, ...]
    points: tuple[dict, ...]
    swept: tuple[str, ...]
    output: Path
    format: str = "csv"

    @property
    def rows_path(self) -> Path:
        return self.output / f"rows.{self.format}"

    def tasks(self) -> list[tuple[dict, int]]:
        """``(settings, seed)`` for every episode, settings-major."""
        return [(p, s) for p in self.points for s in self.seeds]


def _seeds(value) -> tuple[int, ...]:
    def is_int(v: object) -> TypeGuard[int]:
        return isinstance(v, int) and not isinstance(v, bool)

    if isinstance(value, dict):
        extra = sorted(set(value) - {"start", "count"})
        start, count = value.get("start", 0), value.get("count")
        if extra or not is_int(start) or not is_int(count) or count < 1:
            raise InvalidInputError(
                f"[sweep] seeds: expected {{start = int, count = int >= 1}} or a list of ints, got {describe(value)}"
            )
        return tuple(range(start, start + count))
    if isinstance(value, list) and value and all(is_int(v) for v in value):
        if len(set(value)) != len(value):
            raise InvalidInputError(f"[sweep] seeds: expected distinct seeds, got {describe(value)}")
        return tuple(value)
    raise InvalidInputError(
        f"[sweep] seeds: expected {{start = int, count = int >= 1}} or a non-empty list of ints, got {describe(value)}"
    )


def parse_sweep(data: dict, *, output: str | Path | None = None) -> SweepConfig:
    """A :class:`SweepConfig` from the parsed TOML ``data`` (see the module docstring).

    ``output`` overrides ``[sweep] output``. Every settings point is built into its
    dataclasses here, so any bad value is refused before an episode runs.
    """
    allowed = {"sweep", "grid", "list", *_SECTION_NAMES}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise InvalidInputError(f"sweep file: unknown sections {unknown}; expected some of {sorted(allowed)}")
    head = data.get("sweep")
    if not isinstance(head, dict):
        raise InvalidInputError("sweep file: expected a [sweep] section with at least seeds, got none")
    keys = ["format", "output", "planner", "preset", "seeds"]
    unknown = sorted(set(head) - set(keys))
    if unknown:
        raise InvalidInputError(f"[sweep]: unknown keys {unknown}; expected some of {keys}")
    if "seeds" not in head:
        raise InvalidInputError("[sweep] seeds: expected {start = int, count = int} or a list of ints, got nothing")
    seeds = _seeds(head["seeds"])
    labels = head.get("planner", "kinoplan")
    labels = [labels] if isinstance(labels, str) else labels
    if not isinstance(labels, list) or not labels or not all(isinstance(x, str) for x in labels):
        raise InvalidInputError(f"[sweep] planner: expected a planner label or a list of them, got {describe(labels)}")
    bad = [x for x in labels if x not in PLANNER_NAMES]
    if bad:
        raise InvalidInputError(f"[sweep] planner: expected labels among {list(PLANNER_NAMES)}, got {bad}")
    presets = head.get("preset", "default")
    presets = [presets] if isinstance(presets, str) else presets
    if not isinstance(presets, list) or not presets or any(p not in _PRESETS for p in presets):
        raise InvalidInputError(
            f"[sweep] preset: expected one of {list(_PRESETS)} or a list of them, got {describe(head['preset'])}"
        )
    fmt = head.get("format", "csv")
    if fmt not in ROW_FORMATS:
        raise InvalidInputError(f"[sweep] format: expected one of {list(ROW_FORMATS)}, got {describe(fmt)}")
    out = output if output is not None else head.get("output", "out/sweep")
    if not isinstance(out, str | Path) or not str(out):
        raise InvalidInputError(f"[sweep] output: expected a folder path, got {describe(out)}")

    base: dict[str, Any] = {}
    for section in _SECTION_NAMES:
        if section in data:
            base.update(_flat_table(data[section], f"[{section}]", prefix=section + "."))
    _check_setting_names(base, "base sections")

    grid = _flat_table(data.get("grid", {}), "[grid]")
    _check_setting_names(grid, "[grid]")
    for name, values in grid.items():
        if not isinstance(values, list) or not values:
            raise InvalidInputError(f"[grid] {name}: expected a non-empty list of values, got {describe(values)}")
    entries = data.get("list", [{}])
    if isinstance(entries, dict) or not isinstance(entries, list) or not entries:
        raise InvalidInputError(f"[[list]]: expected one or more [[list]] tables, got {describe(entries)}")
    entries = [_flat_table(e, f"[[list]] entry {i + 1}") for i, e in enumerate(entries)]
    for i, entry in enumerate(entries):
        _check_setting_names(entry, f"[[list]] entry {i + 1}")

    points, seen = [], set()
    names = list(grid)
    combos = itertools.product(labels, presets, entries, itertools.product(*grid.values()))
    for label, preset, entry, combo in combos:
        point = {"planner": label, "preset": preset, **base, **entry, **dict(zip(names, combo, strict=True))}
        h = settings_hash(point)
        if h in seen:
            continue
        seen.add(h)
        try:
            _configs(point)
        except InvalidInputError as exc:
            shown = {k: v for k, v in point.items() if k not in base or k in grid or k in entry}
            raise InvalidInputError(f"settings {shown}: {exc}") from None
        points.append(point)
    keys = sorted({k for p in points for k in p}, key=lambda k: (k not in ("planner", "preset"), k))
    swept = tuple(k for k in keys if len({json.dumps(p.get(k), sort_keys=True) for p in points}) > 1)
    return SweepConfig(seeds=seeds, points=tuple(points), swept=swept, output=Path(out), format=fmt)


def load_sweep(path: str | Path, *, output: str | Path | None = None) -> SweepConfig:
    """Read a sweep TOML file (see the module docstring) into a :class:`SweepConfig`."""
    raw = _read_bytes(Path(path), "--config")  # the one check of a settings file (regular, bounded size)
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise InvalidInputError(f"--config: expected a UTF-8 text file, got other bytes in {str(path)!r}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInputError(f"--config: expected valid TOML, got an error: {exc}") from None
    return parse_sweep(data, output=output)


# --------------------------------------------------------------------------- the rows file


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    return json.dumps(value)


def _uncell(text: str):
    if text == "":
        return None
    try:
        return json.loads(text)
    except ValueError:
        return text


class RowStore:
    """The results file of a sweep, appended to by one driver as rows arrive.

    Each row is one line, written whole and flushed at once, so a killed driver leaves
    at most a cut-off last line, which the next open drops. A CSV header grows when a
    row brings a new column (the rare metric that appears only in some episodes, such as
    a plan status): the file is then rewritten with the wider header and renamed into
    place atomically. ``flush`` hands each line to the operating system, which keeps it
    through a killed process; surviving a power cut would take an ``fsync`` per row.

    Opening takes an exclusive lock on ``<rows>.lock``, so two drivers can never write
    the same file.
    """

    def __init__(self, path: str | Path, fmt: str = "csv"):
        if fmt not in ROW_FORMATS:
            raise InvalidInputError(f"format: expected one of {list(ROW_FORMATS)}, got {describe(fmt)}")
        self.path = Path(path)
        self.format = fmt
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._lock = open(self.path.with_name(self.path.name + ".lock"), "w")
        try:
            # Lazy import: POSIX only.
            import fcntl

            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except ImportError:  # pragma: no cover - not POSIX: no lock
            pass
        except OSError:
            self._lock.close()
            raise InvalidInputError(f"output: {self.path} is being written by another sweep right now") from None
        self.columns: list[str] = []
        self.rows: dict[str, dict] = {}
        self._read()
        self._file = open(self.path, "a", newline="")

    def _read(self) -> None:
        if not self.path.exists():
            return
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):  # a line cut off by a kill: drop it
            data = data[: data.rfind(b"\n") + 1]
            with open(self.path, "r+b") as f:
                f.truncate(len(data))
        text = data.decode()
        if self.format == "jsonl":
            for line in text.splitlines():
                if line.strip():
                    row = json.loads(line)
                    self.rows.setdefault(row["key"], row)
            self.columns = list(dict.fromkeys(k for r in self.rows.values() for k in r))
            return
        reader = csv.reader(text.splitlines())
        header = next(reader, None)
        if header is None:
            return
        self.columns = header
        for cells in reader:
            if len(cells) != len(header):
                continue
            row = {k: v if k in _TEXT_COLUMNS else _uncell(v) for k, v in zip(header, cells, strict=True)}
            self.rows.setdefault(row["key"], row)

    @property
    def done(self) -> set[str]:
        """Keys of the rows in the file."""
        return set(self.rows)

    def append(self, row: dict) -> bool:
        """Write ``row`` unless a row with its key is already there; whether it was written."""
        key = str(row["key"])
        if key in self.rows:
            return False
        self.rows[key] = row
        if self.format == "jsonl":
            self._file.write(json.dumps(row) + "\n")
        else:
            new = [k for k in row if k not in self.columns]
            if new:
                self.columns = self.columns + new
                self._rewrite()
            else:
                self._write_lines(self._file, [row])
        self._file.flush()
        return True

    def _write_lines(self, f, rows) -> None:
        w = csv.writer(f, lineterminator="\n")
        for r in rows:
            w.writerow([_cell(r.get(c)) for c in self.columns])

    def _rewrite(self) -> None:
        """The whole file with the current header, then the pending row: atomic by rename."""
        self._file.close()
        tmp = self.path.with_name(self.path.name + ".tmp")
        with open(tmp, "w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerow(self.columns)
            self._write_lines(f, self.rows.values())
        os.replace(tmp, self.path)
        self._file = open(self.path, "a", newline="")

    def close(self) -> None:
        self._file.close()
        self._lock.close()

    def __enter__(self) -> RowStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# --------------------------------------------------------------------------- statistics


def _group_stats(rows: list[dict]) -> dict:
    n = len(rows)
    contacts = sum(1 for r in rows if (r.get("collisions") or 0) > 0)
    reached = [r for r in rows if r.get("reached_goal")]
    success = sum(1 for r in reached if (r.get("collisions") or 0) == 0)
    ttg = [r["time_to_goal"] for r in reached if r.get("time_to_goal") is not None]
    lo, hi = wilson(contacts, n)
    tci = bootstrap_median_ci(ttg)
    return {
        "episodes": n,
        "contact_rate": contacts / n if n else math.nan,
        "contact_rate_ci95": [lo, hi],
        "success_rate": success / n if n else math.nan,
        "reached_rate": len(reached) / n if n else math.nan,
        "time_to_goal_median": float(np.median(ttg)) if ttg else None,
        "time_to_goal_ci95": None if tci is None else list(tci),
    }


def _by_value(rows: list[dict], name: str) -> list[dict]:
    """Statistics of ``rows`` grouped by the value of setting ``name``, in value order."""
    groups: dict[str, list[dict]] = {}
    order: dict[str, Any] = {}
    for r in rows:
        text = json.dumps(r.get(name), sort_keys=True)
        groups.setdefault(text, []).append(r)
        order[text] = r.get(name)
    keys = sorted(groups, key=lambda t: _sort_key(order[t]))
    return [{"value": order[t], **_group_stats(groups[t])} for t in keys]


#: A swept setting with at most this many values splits the plots of the others into
#: one series per value (more would crowd a panel); it is drawn alone otherwise.
_MAX_SERIES = 4


def summarise(rows: list[dict], config: SweepConfig) -> dict:
    """Per settings point, per value of each swept setting (over all other settings), and
    per value of each swept setting split by another one with few values (``split``)."""
    by_hash: dict[str, list[dict]] = {}
    for r in rows:
        by_hash.setdefault(r["settings_hash"], []).append(r)
    names = config.swept or ("planner",)
    points = []
    for p in config.points:
        group = by_hash.get(settings_hash(p), [])
        if group:
            points.append({"settings": {k: p.get(k) for k in names}, **_group_stats(group)})
    marginals = {name: _by_value(rows, name) for name in names}
    split = {}
    for name in names:
        for other in names:
            if other != name and 2 <= len(marginals[other]) <= _MAX_SERIES:
                series = []
                for g in marginals[other]:
                    text = json.dumps(g["value"], sort_keys=True)
                    part = [r for r in rows if json.dumps(r.get(other), sort_keys=True) == text]
                    series.append({"value": g["value"], "groups": _by_value(part, name)})
                split[name] = {"by": other, "series": series}
                break
    return {
        "episodes": len(rows),
        "swept": list(config.swept),
        "points": points,
        "by_setting": marginals,
        "split": split,
    }


def _sort_key(value):
    if isinstance(value, bool) or not isinstance(value, int | float):
        return (1, 0.0, json.dumps(value))
    return (0, float(value), "")


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, float):
        if abs(v) < 1e-12:  # a Wilson bound at 0 successes is 0 up to rounding
            return "0"
        return f"{v:.3g}" if abs(v) < 1e-3 else f"{v:.3f}".rstrip("0").rstrip(".")
    return str(v)


def _markdown(summary: dict) -> str:
    def line(cells):
        return "| " + " | ".join(cells) + " |"

    def stats(g):
        lo, hi = g["contact_rate_ci95"]
        t = g["time_to_goal_ci95"]
        ttg = "–" if t is None else f"{_fmt(g['time_to_goal_median'])} [{_fmt(t[0])}, {_fmt(t[1])}]"
        return [
            str(g["episodes"]),
            f"{_fmt(g['contact_rate'])} [{_fmt(lo)}, {_fmt(hi)}]",
            _fmt(g["success_rate"]),
            _fmt(g["reached_rate"]),
            ttg,
        ]

    head = ["episodes", "contact rate [95 % CI]", "success", "reached", "time to goal median [95 % CI] (s)"]
    out = [f"# Sweep: {summary['episodes']} episodes", ""]
    names = summary["swept"] or ["planner"]
    out += ["## Every settings point", "", line(names + head), "|" + "---|" * (len(names) + len(head))]
    out += [line([_fmt(p["settings"].get(n)) for n in names] + stats(p)) for p in summary["points"]]
    for name, groups in summary["by_setting"].items():
        out += ["", f"## By {name} (over all other settings)", "", line([name, *head]), "|" + "---|" * (1 + len(head))]
        out += [line([_fmt(g["value"]), *stats(g)]) for g in groups]
    return "\n".join(out) + "\n"


def _yerr(centre: np.ndarray, ci: np.ndarray) -> np.ndarray:
    """Error-bar lengths below and above; rounding (a Wilson bound of 1e-17 at 0 contacts)
    never makes one negative."""
    return np.clip([centre - ci[:, 0], ci[:, 1] - centre], 0.0, None)


_COLOURS = ("#c62828", "#1565c0", "#2e7d32", "#6a1b9a")


def _plot(summary: dict, path: Path) -> None:
    """One row of two panels per swept setting: contact rate and median time to goal."""
    # Lazy import: plotting libraries load only when a figure is drawn.
    from ..viz import style

    plt = style.pyplot()
    names = list(summary["by_setting"])
    fig, axes = plt.subplots(len(names), 2, figsize=(10, 3.3 * len(names)), squeeze=False)
    for row, name in enumerate(names):
        values = [g["value"] for g in summary["by_setting"][name]]
        numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
        position = {json.dumps(v, sort_keys=True): i for i, v in enumerate(values)}
        split = summary["split"].get(name)
        if split is None:
            series: list[tuple[str | None, Any]] = [(None, summary["by_setting"][name])]
        else:
            series = [(f"{split['by']} = {_fmt(s['value'])}", s["groups"]) for s in split["series"]]
        span = (max(values) - min(values)) if numeric and len(values) > 1 else 1.0
        top = 0.05
        for k, (label, groups) in enumerate(series):
            colour = _COLOURS[k % len(_COLOURS)]
            colours = (colour, colour) if split is not None else _COLOURS[:2]
            at = [json.dumps(g["value"], sort_keys=True) for g in groups]
            x = np.array([g["value"] if numeric else position[a] for g, a in zip(groups, at, strict=True)], float)
            x = x + (k - (len(series) - 1) / 2) * 0.012 * span  # side by side, not on top of each other
            fmt = "o-" if numeric else "o"
            rate = np.array([g["contact_rate"] for g in groups])
            ci = np.array([g["contact_rate_ci95"] for g in groups])
            top = max(top, float(np.nanmax(ci[:, 1])))
            axes[row, 0].errorbar(x, rate, yerr=_yerr(rate, ci), fmt=fmt, capsize=4, color=colours[0], label=label)
            have = [i for i, g in enumerate(groups) if g["time_to_goal_median"] is not None]
            if have:
                med = np.array([groups[i]["time_to_goal_median"] for i in have])
                tci = np.array([groups[i]["time_to_goal_ci95"] for i in have])
                axes[row, 1].errorbar(x[have], med, yerr=_yerr(med, tci), fmt=fmt, capsize=4, color=colours[1])
        axes[row, 0].set_ylim(0, top * 1.15)
        axes[row, 0].set_ylabel("episodes with contact")
        axes[row, 0].set_title("contact rate (Wilson 95 %)", fontsize=10)
        axes[row, 1].set_ylabel("time to goal [s]")
        axes[row, 1].set_title("median time to goal of arrivals (bootstrap 95 %)", fontsize=10)
        if split is not None:
            axes[row, 0].legend(fontsize=8)
        for ax in axes[row]:
            ax.set_xlabel(name)
            if not numeric:
                ax.set_xticks(range(len(values)), [_fmt(v) for v in values])
                ax.set_xlim(-0.5, len(values) - 0.5)
            elif len(values) > 2 and min(values) > 0 and max(values) / min(values) >= 8:
                ax.set_xscale("log")
                ax.set_xticks(values, [_fmt(v) for v in values])
                ax.minorticks_off()
    n = summary["episodes"]
    per = [p["episodes"] for p in summary["points"]]
    each = (
        ""
        if not per
        else f" ({min(per)} per settings point)"
        if min(per) == max(per)
        else f" ({min(per)}–{max(per)} per settings point)"
    )
    head = f"Sweep over {n} episodes{each}"
    fig.suptitle(head, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --------------------------------------------------------------------------- running


def _bar(total: int, initial: int, enabled: bool):
    if not enabled:
        return None
    try:
        # Lazy import: optional extra (plots): progress bars.
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm comes with the plots extra
        return None
    return tqdm(total=total, initial=initial, desc="sweep", unit="episode", file=sys.stderr, smoothing=0.1)


def run(
    config: SweepConfig,
    *,
    executor: Executor | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    plots: bool = True,
) -> dict:
    """Run every episode of ``config`` not yet in its rows file; write and return the summary.

    Parameters
    ----------
    config : SweepConfig
    executor : Executor, optional
        Where episodes run; by default :func:`~kinoplan.experiments.executors.make_executor`
        for ``scheduler`` (a Dask address) or ``workers`` local processes. An executor
        passed in is used and left open.
    progress : bool
        A progress bar on stderr: episodes done, rate, ETA.
    plots : bool
        Write ``sweep.png`` (needs matplotlib, the ``plots`` extra).
    """
    tasks = config.tasks()
    keys = [row_key(s, seed) for s, seed in tasks]
    if len(set(keys)) != len(keys):  # pragma: no cover - parse_sweep removes duplicates
        raise InvalidInputError("sweep: two episodes share a key")
    with RowStore(config.rows_path, config.format) as store:
        done = store.done
        todo = [t for t, k in zip(tasks, keys, strict=True) if k not in done]
        bar = _bar(len(tasks), len(tasks) - len(todo), progress)
        try:
            if todo:
                own = executor is None
                ex = executor or make_executor(scheduler, workers=workers, initializer=_warm)
                try:
                    for _, row in ex.map_unordered(run_one, todo):
                        store.append(row)
                        if bar is not None:
                            bar.update(1)
                finally:
                    if own:
                        ex.close()
        finally:
            if bar is not None:
                bar.close()
        mine = set(keys)
        rows = [r for k, r in store.rows.items() if k in mine]
    summary = summarise(rows, config)
    out = config.output
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    (out / "summary.md").write_text(_markdown(summary))
    if plots and rows:
        _plot(summary, out / "sweep.png")
    return summary


def run_cli(args) -> dict:
    """``kinoplan sweep``: ``args.config``, ``args.scheduler``, ``args.workers``, ``args.out``."""
    config = load_sweep(args.config, output=args.out)
    where = args.scheduler or f"{args.workers or os.cpu_count() or 1} local worker processes"
    n = len(config.seeds) * len(config.points)
    print(f"sweep: {len(config.points)} settings x {len(config.seeds)} seeds = {n} episodes on {where}")
    print(f"rows -> {config.rows_path} (rerun the same command to resume)")
    summary = run(config, scheduler=args.scheduler, workers=args.workers, plots=not args.no_plots)
    print(_markdown(summary))
    print(f"summary -> {config.output / 'summary.md'}" + ("" if args.no_plots else f", {config.output / 'sweep.png'}"))
    return summary
