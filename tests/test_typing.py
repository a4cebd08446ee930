"""The type checker passes over every module but the compiled kernels (the set and its
exceptions are configured in pyproject.toml, ``[tool.mypy]``)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

if os.environ.get("CI", "").lower() == "true":
    import mypy  # noqa: F401  (the test extra installs it: a missing one must fail in CI)
else:
    pytest.importorskip("mypy", reason="mypy is not installed (pip install -e '.[test]')")


def test_mypy_passes():
    run = subprocess.run(
        [sys.executable, "-m", "mypy", "--no-error-summary", "--cache-dir", str(ROOT / ".mypy_cache")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stdout + run.stderr


def test_the_package_ships_its_types():
    # PEP 561: without the marker a user's checker ignores these annotations.
    assert (ROOT / "src" / "kinoplan" / "py.typed").is_file()
    from importlib.resources import files

    assert files("kinoplan").joinpath("py.typed").is_file()
