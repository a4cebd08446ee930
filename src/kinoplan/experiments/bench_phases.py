"""``kinoplan bench phases``: where a plan's time goes, phase by phase, as the tree grows.

The planner's loop is built a second time with time stamps between its phases
(``KINOPLAN_PHASES=1``; :func:`kinoplan._jit.stamp`, the processor's cycle counter) in a
child process. That build is compiled afresh each time (about a minute) and never
cached, so the ordinary build, which carries no stamp, is left as it is. The child grows
bench planner's trees (corner to corner among 8 moving robots, p = 0.1, no direct edge)
to each size and reports every phase in microseconds per node of the final tree:

* the neighbour queries' preparation, shared by both queries of an iteration: the bound
  pass over every node, the two first cuts and the two first candidate lists;
* the walks of the candidate parents and children (exact solves, certificates, top-k);
* the choice of parent (edge checks, cheapest first), the insertion and rewiring, the
  goal samples;
* what the stamps do not cover: the loop itself and the stamps (~10 per iteration), and
  outside the compiled loop the Python driver (the run's arrays and packed world,
  drawing samples, growing the arrays).

From the first size to the last it also gives the growth of the time per node, of the
time per node without the preparation (what a neighbour search that cost nothing would
leave), of the walks, and of the mean ``k``: the numbers that say which part of the
planner a faster search could still reach.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import kinoplan as kp
from kinoplan._jit import stamp
from kinoplan.experiments.bench_planner import (
    SCALING_ROUNDS,
    _grow_tree,
    _grown_run,
    _mean_k,
    fastest_rounds,
    paired_growth,
    paired_text,
    per_round,
    scenario,
)
from kinoplan.planning import _kernels as K

__all__ = ["PHASE_NAMES", "SIZES", "run"]

#: Tree sizes of the full run (``quick``: the first two).
SIZES = (1000, 3000, 10000)
QUICK_SIZES = (300, 1000)
#: The rows of the table, in the order of an iteration.
PHASE_NAMES = (
    "bound pass",
    "first cuts",
    "first lists",
    "parents' walk",
    "choose parent",
    "children's walk",
    "insert, rewire",
    "goal samples",
    "loop, stamps",
    "driver",
)
#: Rows that make up the neighbour queries' preparation.
PREPARATION = ("bound pass", "first cuts", "first lists")
WALKS = ("parents' walk", "children's walk")


def _ticks_per_second(seconds: float = 0.1) -> float:
    """The rate of :func:`kinoplan._jit.stamp`, against ``time.perf_counter``."""
    stamp()  # compiled before it is timed
    t0 = time.perf_counter()
    s0 = stamp()
    while time.perf_counter() - t0 < seconds:
        pass
    s1 = stamp()
    return (s1 - s0) / (time.perf_counter() - t0)


def _phases_per_node(counters, ticks_per_us: float, wall_us: float, n: int) -> dict:
    """One grown tree's phases [us per node] from its counters and the wall time of its growth."""

    def us(slot):
        return float(counters[slot]) / ticks_per_us

    cuts = us(K.P_CUTS)
    lists = us(K.P_LISTS)
    parts = {
        "bound pass": us(K.P_PREPARE) - cuts - lists,
        "first cuts": cuts,
        "first lists": lists,
        "parents' walk": us(K.P_PARENTS),
        "choose parent": us(K.P_CHOOSE),
        "children's walk": us(K.P_CHILDREN),
        "insert, rewire": us(K.P_REWIRE),
        "goal samples": us(K.P_GOAL_SAMPLES),
    }
    iterations = us(K.P_ITERATIONS)
    parts["loop, stamps"] = iterations - sum(parts.values())
    parts["driver"] = wall_us - iterations
    return {name: value / n for name, value in parts.items()}


def _child(sizes, seeds, progress: bool, rounds: int = SCALING_ROUNDS) -> dict:
    """Measure, in a process built with ``KINOPLAN_PHASES=1``: for each of ``sizes``, the
    mean over ``seeds`` of each phase per node and of the wall time per node, each seed's
    taken from the fastest of ``rounds`` growths. A round grows every size in turn, so a
    drift of the machine's speed reaches all sizes alike."""
    from tqdm import tqdm  # (the plots extra, as bench planner's)

    if not K.PHASES:
        raise RuntimeError("bench phases: the kernels were built without KINOPLAN_PHASES=1")
    t = time.perf_counter()
    _grown_run(0, 300)  # compiles the stamped build
    compile_s = time.perf_counter() - t
    ticks_per_us = _ticks_per_second() / 1e6
    worlds = {seed: scenario(seed) for seed in seeds}

    def measure(n, seed):
        world, start, goal = worlds[seed]
        t = time.perf_counter()
        run = _grow_tree(world, start, goal, seed, n)
        wall_us = 1e6 * (time.perf_counter() - t)
        nodes = int(run.kt.counters[K.N_NODES])
        per_node = wall_us / nodes
        return per_node, (per_node, _phases_per_node(run.kt.counters, ticks_per_us, wall_us, nodes))

    bar = tqdm(total=rounds * len(sizes) * len(seeds), desc="bench phases", disable=not progress, unit="plan")
    times: dict = {}
    best = fastest_rounds(sizes, seeds, rounds, measure, bar, times)
    bar.close()
    rows = []
    for n in sizes:
        kept = [best[n, seed] for seed in seeds]
        rows.append(
            {
                "tree_size": n,
                "us_per_node": float(np.mean([wall for wall, _ in kept])),
                "phases_us_per_node": {name: float(np.mean([p[name] for _, p in kept])) for name in PHASE_NAMES},
                "us_per_node_rounds": per_round(times, n),  # wall us per node (for paired_growth)
            }
        )
    return {"compile_s": compile_s, "ticks_per_us": ticks_per_us, "seeds": list(seeds), "rounds": rounds, "rows": rows}


def _growth(rows, neighbor_factor: float) -> dict:
    """From the first row's size to the last's: the factors by which each part per node grows."""
    first, last = rows[0], rows[-1]

    def total(row, names):
        return sum(row["phases_us_per_node"][name] for name in names)

    mean_k = _mean_k((first["tree_size"], last["tree_size"]), neighbor_factor)
    return {
        "from": first["tree_size"],
        "to": last["tree_size"],
        "per_node": last["us_per_node"] / first["us_per_node"],
        "per_node_paired": paired_growth((first, last), first["tree_size"], last["tree_size"]),
        "without_preparation": (last["us_per_node"] - total(last, PREPARATION))
        / (first["us_per_node"] - total(first, PREPARATION)),
        "preparation": total(last, PREPARATION) / total(first, PREPARATION),
        "walks": total(last, WALKS) / total(first, WALKS),
        "mean_k": mean_k[last["tree_size"]] / mean_k[first["tree_size"]],
    }


def _print_table(res: dict) -> None:
    rows = res["rows"]
    head = "".join(f"{r['tree_size']:>12,d}" for r in rows)
    print(f"\nphases [us per node]; tree sizes{head}")
    for name in PHASE_NAMES:
        print(f"  {name:<30s}" + "".join(f"{r['phases_us_per_node'][name]:12.2f}" for r in rows))
    print(f"  {'plan (wall)':<30s}" + "".join(f"{r['us_per_node']:12.2f}" for r in rows))
    g = res.get("growth")
    if g:
        paired = g["per_node_paired"]
        if paired is not None:
            print(f"from {g['from']} to {g['to']} nodes, per node: {paired_text(paired)}")
        print(
            f"from {g['from']} to {g['to']} nodes, per node between the fastest: x{g['per_node']:.2f} in all; "
            f"x{g['without_preparation']:.2f} without the preparation (a neighbour search that cost nothing); "
            f"the preparation x{g['preparation']:.2f}, the walks x{g['walks']:.2f}, the mean k x{g['mean_k']:.2f}"
        )
    seeds = res["seeds"]
    which = f"seed {seeds[0]}" if len(seeds) == 1 else f"seeds {seeds[0]}-{seeds[-1]}, mean over them"
    which += f", each the fastest of {res['rounds']} rounds over all sizes" if res["rounds"] > 1 else ""
    print(f"({which}; the stamped build compiled in {res['compile_s']:.0f} s; {res['ticks_per_us']:.0f} ticks per us)")


def run(
    out_dir, quick: bool = False, progress: bool = True, *, sizes=None, runs: int | None = None, rounds=None, jit="1"
) -> dict:
    """Profile the planner's phases over tree sizes; writes ``phases.json`` and prints a table.

    Parameters
    ----------
    out_dir : path
        Where ``phases.json`` goes.
    quick : bool
        Sizes :data:`QUICK_SIZES`, one seed and one round instead of :data:`SIZES`,
        three seeds and bench planner's :data:`SCALING_ROUNDS` rounds.
    progress : bool
        Show a tqdm progress bar (the child's, on standard error).
    sizes, runs, rounds :
        Override the sizes, the number of seeds (1000, 1001, ...) and of rounds.
    jit : str
        ``KINOPLAN_JIT`` of the child: "1" profiles compiled code; "0" the same loop as
        Python (stamps from ``time.perf_counter_ns``; slow, for tests).
    """
    sizes = tuple(sizes or (QUICK_SIZES if quick else SIZES))
    seeds = range(1000, 1000 + (runs or (1 if quick else 3)))
    rounds = rounds or (1 if quick else SCALING_ROUNDS)
    env = dict(os.environ, KINOPLAN_PHASES="1", KINOPLAN_JIT=jit, KINOPLAN_NO_BACKGROUND_WARMUP="1")
    args = json.dumps({"sizes": list(sizes), "seeds": list(seeds), "progress": progress, "rounds": rounds})
    done = subprocess.run(
        [sys.executable, "-m", "kinoplan.experiments.bench_phases", args],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
        check=True,
    )
    res = json.loads(done.stdout.strip().splitlines()[-1])
    if len(res["rows"]) > 1:
        res["growth"] = _growth(res["rows"], kp.PlannerConfig().neighbor_factor)
    _print_table(res)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "phases.json").write_text(json.dumps(res, indent=2))
    return res


if __name__ == "__main__":
    _args = json.loads(sys.argv[1])
    print(json.dumps(_child(_args["sizes"], _args["seeds"], _args["progress"], _args["rounds"])))
