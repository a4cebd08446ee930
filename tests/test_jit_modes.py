"""kinoplan._jit's modes, each in a fresh interpreter with its own empty Numba cache."""

import os
import subprocess
import sys
import time

PROBE = (
    "import kinoplan as kp; from kinoplan import _jit; "
    "r = kp.plan(kp.World(), [-2.0, 0.0, 0.0, 0.0], [2.0, 1.0, 0.0, 0.0], rng=0); "
    "print(_jit.JIT_ENABLED, _jit.COLD_CACHE, r.status.name)"
)


def _probe(cache, **env):
    full = {k: v for k, v in os.environ.items() if not k.startswith(("KINOPLAN_", "NUMBA_DISABLE"))}
    full.update(NUMBA_CACHE_DIR=str(cache), **env)
    out = subprocess.run([sys.executable, "-c", PROBE], env=full, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_auto_mode_plans_as_python_on_a_cold_cache_without_background_work(tmp_path):
    assert _probe(tmp_path, KINOPLAN_NO_BACKGROUND_WARMUP="1") == ["False", "True", "SOLVED"]
    assert not any(p.name.startswith("kinoplan-jit-") for p in tmp_path.iterdir())


def test_disable_and_force(tmp_path):
    assert _probe(tmp_path, KINOPLAN_DISABLE_JIT="1")[:2] == ["False", "False"]
    assert _probe(tmp_path, KINOPLAN_JIT="0")[:2] == ["False", "False"]
    assert _probe(tmp_path, KINOPLAN_JIT="1")[:2] == ["True", "False"]


def test_background_warmup_makes_the_next_process_compiled(tmp_path):
    assert _probe(tmp_path) == ["False", "True", "SOLVED"]  # cold: starts the background compile
    deadline = time.time() + 240
    while time.time() < deadline and not any(p.name.startswith("kinoplan-jit-warm-") for p in tmp_path.iterdir()):
        time.sleep(1.0)
    names = [p.name for p in tmp_path.iterdir()]
    assert any(n.startswith("kinoplan-jit-warm-") for n in names), names
    assert not any(n.startswith("kinoplan-jit-warming-") for n in names)
    assert _probe(tmp_path) == ["True", "False", "SOLVED"]
