"""kinoplan._jit's modes, each in a fresh interpreter with its own empty Numba cache."""

import os
import subprocess
import sys
import time

from jit_probe import FLAGS, finish_probe, probe, start_probe, wait_until_warm


def test_auto_mode_plans_as_python_on_a_cold_cache_without_background_work(tmp_path):
    assert probe(tmp_path, KINOPLAN_NO_BACKGROUND_WARMUP="1") == ["False", "True", "SOLVED"]
    assert not any(p.name.startswith("kinoplan-jit-") for p in tmp_path.iterdir())


def test_disable_and_force(tmp_path):
    assert probe(tmp_path, KINOPLAN_DISABLE_JIT="1")[:2] == ["False", "False"]
    assert probe(tmp_path, KINOPLAN_JIT="0")[:2] == ["False", "False"]
    # Forced on a cold cache, the kernels compile when first called. That compile is the
    # one test_background_warmup_makes_the_next_process_compiled waits for (the background
    # compile forces the mode), so here only the mode is read.
    assert probe(tmp_path, FLAGS, KINOPLAN_JIT="1") == ["True", "False"]


def test_background_warmup_makes_the_next_process_compiled(tmp_path, early_cold_probe):
    """A cold process plans as Python and starts the compile in the background (niced);
    the next process is compiled. In a whole run the first probe starts with the session
    (tests/conftest.py), so the ~1.5 min compile runs beside the other tests."""
    folder, proc = early_cold_probe or (tmp_path, start_probe(tmp_path))
    assert finish_probe(proc) == ["False", "True", "SOLVED"]  # cold: starts the background compile
    wait_until_warm(folder, proc, timeout=240)
    names = [p.name for p in folder.iterdir()]
    assert any(n.startswith("kinoplan-jit-warm-") for n in names), names
    assert not any(n.startswith("kinoplan-jit-warming-") for n in names)
    assert probe(folder) == ["True", "False", "SOLVED"]


def test_flushed_caches_compile_a_function_whose_callee_changed(tmp_path):
    """Numba checks a cached function against its own file only: after the callee's file
    changes, the caller loads its old machine code until flush_caches empties its cache."""
    (tmp_path / "callee.py").write_text("from numba import njit\n\n@njit(cache=True)\ndef g():\n    return 1\n")
    (tmp_path / "caller.py").write_text(
        "from numba import njit\nfrom callee import g\n\n@njit(cache=True)\ndef f():\n    return g()\n"
    )
    env = {k: v for k, v in os.environ.items() if not k.startswith(("KINOPLAN_", "NUMBA_"))}
    env.update(NUMBA_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=str(tmp_path))

    def run(code):
        out = subprocess.run(
            [sys.executable, "-c", code], env=env, cwd=tmp_path, capture_output=True, text=True, timeout=120
        )
        assert out.returncode == 0, out.stderr
        return out.stdout.strip()

    assert run("import caller; print(caller.f())") == "1"
    (tmp_path / "callee.py").write_text("from numba import njit\n\n@njit(cache=True)\ndef g():\n    return 2\n")
    os.utime(tmp_path / "callee.py", (time.time() + 5, time.time() + 5))
    assert run("import caller; print(caller.f())") == "1"  # stale: the hazard itself
    flushed = "import caller; from kinoplan._jit import flush_caches; n = flush_caches([caller]); print(n, caller.f())"
    assert run(flushed) == "2 2"  # f and the g it imports
    assert run("import caller; print(caller.f())") == "2"  # and cached afresh


def test_warmup_empties_the_cache_only_when_the_sources_changed(monkeypatch, tmp_path):
    import kinoplan as kp
    from kinoplan import _jit, warmup

    monkeypatch.setenv("KINOPLAN_JIT", "1")  # warmup sets it; restored afterwards
    calls = []
    monkeypatch.setattr(_jit, "flush_caches", lambda modules: calls.append(modules) or len(modules))
    monkeypatch.setattr(_jit, "marker_path", lambda kind="warm": tmp_path / f"kinoplan-jit-{kind}")
    edited = tmp_path / f"kinoplan-jit-warm-{kp.__version__}-0123456789abcdef"  # other sources, earlier
    other_version = tmp_path / "kinoplan-jit-warm-0.0.1-0123456789abcdef"
    edited.write_text("")
    other_version.write_text("")
    warmup.warmup()  # no marker for these sources: emptied, compiled, marked warm
    assert (tmp_path / "kinoplan-jit-warm").exists()
    # The cache holds this code now: back at those sources, it must be cold.
    assert not edited.exists() and other_version.exists()
    (modules,) = calls
    names = {m.__name__ for m in modules}
    assert {"kinoplan.planning._kernels", "kinoplan._poly", "kinoplan.world.collision"} <= names
    warmup.warmup()  # warm: loaded as cached
    assert len(calls) == 1


def test_without_refcounts_nothing_may_allocate_and_python_ignores_the_option():
    import numba
    import numpy as np
    import pytest

    from kinoplan import _jit

    def total(n):
        return np.ones(n).sum()

    def first(a):
        return a[0]

    assert _jit.JIT_ENABLED  # the test session compiles (tests/conftest.py)
    with pytest.raises(numba.core.errors.TypingError):
        _jit.njit(cache=False, refcounts=False)(total)(3)
    assert _jit.njit(cache=False)(total)(3) == 3.0
    assert _jit.njit(cache=False, refcounts=False)(first)(np.arange(2.0, 4.0)) == 2.0
    # As plain Python the option changes nothing, in either decorator form.
    assert _jit._identity(first, refcounts=False) is first
    assert _jit._identity(refcounts=False)(first) is first


def test_the_planner_loop_and_the_kernels_it_shares_compile_without_refcounts():
    """Numba compiles a callee with its first caller's flags and keeps one version per
    signature: a leaf the loop shares with Python callers must carry the flag itself, or
    whichever compiles first decides whether the loop counts references."""
    from numba.core.registry import CPUDispatcher

    from kinoplan import _cubic, _poly
    from kinoplan.dynamics import double_integrator, limits
    from kinoplan.planning import _kernels
    from kinoplan.world import collision

    counting = set()
    for module in (_kernels, double_integrator, limits, _cubic, _poly, collision):
        for value in vars(module).values():
            if isinstance(value, CPUDispatcher) and value.targetoptions.get("_nrt", True):
                counting.add(f"{value.py_func.__module__}.{value.py_func.__name__}")
    # The only ones left allocate their results or work arrays, and the loop calls none.
    assert counting == {
        "kinoplan.world.collision.edge_first_contact",
        "kinoplan.world.collision.edges_first_contact",
        "kinoplan.dynamics.limits.fit_durations",
    }


def test_the_background_compile_is_started_niced_and_named_in_its_lock(monkeypatch, tmp_path):
    from kinoplan import _jit

    started = []

    class FakeProcess:
        pid = 4242

        def __init__(self, args, **kwargs):
            started.append(args)

    monkeypatch.setattr(_jit, "COLD_CACHE", True)
    monkeypatch.setattr(_jit, "_warming_started", False)
    monkeypatch.delenv("KINOPLAN_NO_BACKGROUND_WARMUP", raising=False)
    monkeypatch.setattr(_jit, "marker_path", lambda kind="warm": tmp_path / f"kinoplan-jit-{kind}")
    monkeypatch.setattr(_jit.subprocess, "Popen", FakeProcess)
    _jit.ensure_warming()
    _jit.ensure_warming()  # once per process
    assert started == [[sys.executable, "-m", "kinoplan.warmup", "--background"]]
    assert (tmp_path / "kinoplan-jit-warming").read_text() == "4242"  # the compiling process


def test_lower_priority_makes_the_process_nicer():
    code = (
        "import os; from kinoplan.warmup import lower_priority; n = os.nice(0); print(lower_priority(), os.nice(0) - n)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.split() == ["True", "10"]
