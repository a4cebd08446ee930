"""Test-session set-up: always compile the kernels (a cold cache would otherwise make this
process run them as plain Python, see kinoplan._jit). Subprocess tests that want the
plain-Python path set KINOPLAN_DISABLE_JIT=1 themselves."""

import importlib.util
import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

import pytest

from jit_probe import compile_pid, start_probe, wait_until_warm
from mypy_check import start_mypy
from session_cache import adopt_numba_cache, own_cache_is_cold

os.environ["KINOPLAN_JIT"] = "1"
os.environ.setdefault("KINOPLAN_NO_BACKGROUND_WARMUP", "1")


def pytest_addoption(parser):
    parser.addoption(
        "--fuzz-long",
        action="store_true",
        help="deeper property-based fuzz runs (same as KINOPLAN_FUZZ=long); see tests/fuzzing.py",
    )


def pytest_configure(config):
    if config.getoption("--fuzz-long"):
        os.environ["KINOPLAN_FUZZ"] = "long"


# The background-compile test (tests/test_jit_modes.py) waits for a compile from a cold
# cache, ~1.5 min on a slow processor. In a run of more tests than that one, its first
# probe starts with the session, so that the compile (niced, as it is for users) runs on
# the other core beside the other tests, and the test finds it done.
_BACKGROUND_TEST = "test_jit_modes.py::test_background_warmup_makes_the_next_process_compiled"
_EARLY_PROBE = pytest.StashKey[tuple]()


def pytest_collection_finish(session):
    items = session.items
    if len(items) > 1 and any(item.nodeid.endswith(_BACKGROUND_TEST) for item in items):
        folder = Path(tempfile.mkdtemp(prefix="kinoplan-cold-cache-"))
        session.config.stash[_EARLY_PROBE] = (folder, start_probe(folder))


# That compile is the same one this session does itself on a cold cache (~1.5 min). So
# when this session's cache is cold, before the first test outside tests/dynamics (whose
# kernels are small) the session waits for that compile to finish, if it is still running,
# and copies its Numba cache files into its own where it has none yet. (A file it lacks
# after all is compiled as usual.)
#
# From then on the other core is mostly idle, so the type check (~30 s from a fresh clone)
# starts there, niced, and tests/test_typing.py collects its verdict.
_ADOPTED = pytest.StashKey[bool]()
_MYPY_TEST = "test_typing.py::test_mypy_passes"
_EARLY_MYPY = pytest.StashKey[subprocess.Popen]()


def pytest_runtest_setup(item):
    config = item.config
    if config.stash.get(_ADOPTED, False) or item.path.parent.name == "dynamics":
        return
    config.stash[_ADOPTED] = True
    early = config.stash.get(_EARLY_PROBE, None)
    if early is not None:
        _adopt_the_background_compile(*early)
    items = item.session.items
    if len(items) > 1 and any(i.nodeid.endswith(_MYPY_TEST) for i in items) and _mypy_installed():
        config.stash[_EARLY_MYPY] = start_mypy(niced=True)


def _mypy_installed() -> bool:
    return importlib.util.find_spec("mypy") is not None


def _adopt_the_background_compile(folder: Path, proc: subprocess.Popen) -> None:
    if own_cache_is_cold() and wait_until_warm(folder, proc, timeout=300):
        try:
            adopt_numba_cache(folder)
        except OSError:
            pass  # (the session compiles what it lacks, as without the copy)


def pytest_sessionfinish(session):
    mypy = session.config.stash.get(_EARLY_MYPY, None)
    if mypy is not None and mypy.poll() is None:
        mypy.kill()
        mypy.wait()
    early = session.config.stash.get(_EARLY_PROBE, None)
    if early is None:
        return
    folder, proc = early
    if proc.poll() is None:
        proc.kill()
        proc.wait()
    pid = compile_pid(folder)  # the compile, if still running
    if pid is not None:
        try:
            os.kill(pid, signal.SIGTERM)
        except OSError:
            pass
    shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture
def early_mypy(request):
    """The type check started by the session (:func:`mypy_check.start_mypy`), or None."""
    return request.config.stash.get(_EARLY_MYPY, None)


@pytest.fixture
def early_cold_probe(request):
    """``(cache folder, probe process)`` started with the session, or None."""
    return request.config.stash.get(_EARLY_PROBE, None)
