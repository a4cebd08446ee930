"""The type checker passes over every module but the compiled kernels (the set and its
exceptions are configured in pyproject.toml, ``[tool.mypy]``)."""

import os
from pathlib import Path

import pytest

from mypy_check import finish_mypy, start_mypy

ROOT = Path(__file__).resolve().parents[1]

if os.environ.get("CI", "").lower() == "true":
    import mypy  # noqa: F401  (the test extra installs it: a missing one must fail in CI)
else:
    pytest.importorskip("mypy", reason="mypy is not installed (pip install -e '.[test]')")


def test_mypy_passes(early_mypy):
    """(In a whole run the session has started the check earlier, niced: tests/conftest.py.)"""
    code, out = finish_mypy(early_mypy or start_mypy())
    assert code == 0, out


def test_the_package_ships_its_types():
    # PEP 561: without the marker a user's checker ignores these annotations.
    assert (ROOT / "src" / "kinoplan" / "py.typed").is_file()
    from importlib.resources import files

    assert files("kinoplan").joinpath("py.typed").is_file()
