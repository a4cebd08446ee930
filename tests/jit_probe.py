"""A fresh interpreter that plans once with its own Numba cache, for the JIT-mode tests
(tests/test_jit_modes.py) and the session's early start of the background-compile test
(tests/conftest.py)."""

import os
import subprocess
import sys
import time
from pathlib import Path

PROBE = (
    "import kinoplan as kp; from kinoplan import _jit; "
    "r = kp.plan(kp.World(), [-2.0, 0.0, 0.0, 0.0], [2.0, 1.0, 0.0, 0.0], rng=0); "
    "print(_jit.JIT_ENABLED, _jit.COLD_CACHE, r.status.name)"
)


#: The mode alone: import kinoplan (the mode is set then) and plan nothing, so nothing compiles.
FLAGS = "from kinoplan import _jit; print(_jit.JIT_ENABLED, _jit.COLD_CACHE)"


def start_probe(cache, code=PROBE, **env) -> subprocess.Popen:
    """Start the probe (or ``code``) with ``cache`` as its Numba cache (and marker
    folder), the session's kinoplan settings removed and ``env`` added."""
    full = {k: v for k, v in os.environ.items() if not k.startswith(("KINOPLAN_", "NUMBA_DISABLE"))}
    full.update(NUMBA_CACHE_DIR=str(cache), **env)
    return subprocess.Popen(
        [sys.executable, "-c", code], env=full, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def finish_probe(proc: subprocess.Popen) -> list:
    """The probe's printed words: JIT enabled, cache cold, plan status."""
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    return out.split()


def probe(cache, code=PROBE, **env) -> list:
    return finish_probe(start_probe(cache, code, **env))


def compile_pid(folder: Path) -> int | None:
    """The pid of the background compile into ``folder`` while it runs (its lock names
    it, and that pid is still a kinoplan.warmup process, not a reused one), else None."""
    for lock in folder.glob("kinoplan-jit-warming-*"):
        try:
            pid = int(lock.read_text())
            if b"kinoplan.warmup" in Path(f"/proc/{pid}/cmdline").read_bytes():
                return pid
        except (ValueError, OSError):
            pass
    return None


def wait_until_warm(folder: Path, proc: subprocess.Popen, timeout: float) -> bool:
    """Wait, up to ``timeout`` s, for the background compile that the probe ``proc``
    started into ``folder`` to mark it warm; False if it does not (or no compile runs
    once the probe has ended)."""
    deadline = time.monotonic() + timeout
    while not any(folder.glob("kinoplan-jit-warm-*")):
        if time.monotonic() > deadline or (proc.poll() is not None and compile_pid(folder) is None):
            return False
        time.sleep(0.5)
    return True
