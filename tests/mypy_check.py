"""The type check of tests/test_typing.py as a process, so that a whole test session can
start it early and niced (tests/conftest.py) and the test only collects its verdict."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def start_mypy(niced: bool = False) -> subprocess.Popen:
    """``python -m mypy`` over the configured modules (pyproject.toml, ``[tool.mypy]``),
    its cache in the checkout; ``niced``: at the background compile's lower priority
    (:func:`kinoplan.warmup.lower_priority`)."""
    # Lazy import: tests/conftest.py imports this module before it sets KINOPLAN_JIT,
    # which kinoplan reads when it is first imported.
    from kinoplan.warmup import lower_priority

    return subprocess.Popen(
        [sys.executable, "-m", "mypy", "--no-error-summary", "--cache-dir", str(ROOT / ".mypy_cache")],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        preexec_fn=lower_priority if niced else None,
    )


def finish_mypy(proc: subprocess.Popen, timeout: float = 600) -> tuple[int, str]:
    """The exit code and output of a check started by :func:`start_mypy`."""
    out, _ = proc.communicate(timeout=timeout)
    return proc.returncode, out
