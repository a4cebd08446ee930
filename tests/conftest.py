"""Test-session set-up: always compile the kernels (a cold cache would otherwise make this
process run them as plain Python, see kinoplan._jit). Subprocess tests that want the
plain-Python path set KINOPLAN_DISABLE_JIT=1 themselves."""

import os
import shutil
import signal
import tempfile
from pathlib import Path

import pytest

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
        from jit_probe import start_probe

        folder = Path(tempfile.mkdtemp(prefix="kinoplan-cold-cache-"))
        session.config.stash[_EARLY_PROBE] = (folder, start_probe(folder))


def pytest_sessionfinish(session):
    early = session.config.stash.get(_EARLY_PROBE, None)
    if early is None:
        return
    folder, proc = early
    if proc.poll() is None:
        proc.kill()
        proc.wait()
    for lock in folder.glob("kinoplan-jit-warming-*"):  # the compile, if still running: its pid
        try:
            pid = int(lock.read_text())
            if b"kinoplan.warmup" in Path(f"/proc/{pid}/cmdline").read_bytes():  # not a reused pid
                os.kill(pid, signal.SIGTERM)
        except (ValueError, OSError):
            pass
    shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture
def early_cold_probe(request):
    """``(cache folder, probe process)`` started with the session, or None."""
    return request.config.stash.get(_EARLY_PROBE, None)
