"""The examples in the docstrings run and print what they say (every module that has one).

A module whose optional extra is missing is skipped with the reason, except under CI,
which installs every extra the examples need.
"""

import doctest
import importlib
import os
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
MODULES = sorted(
    ".".join(p.relative_to(SRC).with_suffix("").parts)
    for p in (SRC / "kinoplan").rglob("*.py")
    if "__pycache__" not in p.parts and ">>> " in p.read_text(encoding="utf-8")
)


def test_the_examples_are_found():
    # The runner below must see the public modules' examples, not silently nothing.
    assert {"kinoplan.trajectory", "kinoplan.planning.rrt_star", "kinoplan.online.navigator"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    try:
        module = importlib.import_module(name)
    except ImportError as exc:
        if os.environ.get("CI", "").lower() == "true" or (exc.name or "").startswith("kinoplan"):
            raise
        pytest.skip(f"{name} needs {exc.name}, which is not installed")
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = [t for t in finder.find(module, name) if t.examples]
    assert tests, f"{name} has '>>> ' in its source but no example was found"
    report: list[str] = []
    for test in tests:
        runner.run(test, out=report.append)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, "".join(report)
