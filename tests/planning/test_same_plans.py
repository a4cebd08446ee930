"""The kernel refactors (records, fitted limits, growing arrays) change no plan: plans for
fixed seeds recorded with the code before them (data/plans_before_refactor.json, made by
the planner at commit 7933612) come out the same, trees crossing the 1024-slot growth
step included. Without hard limits nothing was meant to change."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import kinoplan as kp
from kinoplan.experiments.bench_planner import scenario

RECORD = json.loads((Path(__file__).parent / "data" / "plans_before_refactor.json").read_text())


@pytest.mark.parametrize("case", sorted(RECORD))
def test_plan_matches_the_record(warm_planner, case):
    seed, n, direct = case.split("-")
    seed, n, direct = int(seed), int(n), direct == "True"
    want = RECORD[case]
    world, start, goal = scenario(1000 + seed)
    res = kp.plan(world, start, goal, kp.PlannerConfig(tree_size=n, try_direct=direct), rng=seed)
    assert res.status.value == want["status"]
    assert res.tree_size == want["tree_size"]
    if want["cost"] is None:
        assert math.isinf(res.cost)
    else:
        assert res.cost == pytest.approx(want["cost"], rel=1e-12)
    tree = res.tree
    if "parents" in want:
        np.testing.assert_array_equal(tree.parents, want["parents"])
    else:
        chain = [tree.goal_index]
        while tree.parents[chain[-1]] >= 0:
            chain.append(int(tree.parents[chain[-1]]))
        assert (chain if tree.goal_index >= 0 else []) == want["goal_path"]
