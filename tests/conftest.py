"""Test-session set-up: always compile the kernels (a cold cache would otherwise make this
process run them as plain Python, see kinoplan._jit). Subprocess tests that want the
plain-Python path set KINOPLAN_DISABLE_JIT=1 themselves."""

import os
import shutil
import signal
import tempfile
import time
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


# That compile is the same one this session does itself on a cold cache (~1.5 min). So
# when this session's cache is cold, before the first test outside tests/dynamics (whose
# kernels are small) the session waits for that compile to finish, if it is still running,
# and copies its Numba cache files into its own where it has none yet. (A file it lacks
# after all is compiled as usual.)
_ADOPTED = pytest.StashKey[bool]()


def pytest_runtest_setup(item):
    early = item.config.stash.get(_EARLY_PROBE, None)
    if early is None or item.config.stash.get(_ADOPTED, False) or item.path.parent.name == "dynamics":
        return
    item.config.stash[_ADOPTED] = True
    folder, proc = early
    if not _own_cache_is_cold():
        return
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not any(folder.glob("kinoplan-jit-warm-*")):
        if proc.poll() is not None and not _compile_running(folder):
            return  # no compile to wait for (it failed, or never started)
        time.sleep(0.5)
    if any(folder.glob("kinoplan-jit-warm-*")):
        adopt_numba_cache(folder)


def _package_dir() -> Path:
    import kinoplan

    return Path(os.path.abspath(kinoplan.__file__)).parent  # (as Numba names the sources)


def _own_cache_dir(source_dir: Path) -> Path:
    """Where this process's Numba keeps the cache of the sources in ``source_dir``."""
    from numba.core.caching import _CacheLocator

    own = os.environ.get("NUMBA_CACHE_DIR")
    if own:
        return Path(own) / _CacheLocator.get_suitable_cache_subpath(str(source_dir / "any.py"))
    return source_dir / "__pycache__"


def _own_cache_is_cold() -> bool:
    """No compiled planner loop in this process's cache yet."""
    return not any(_own_cache_dir(_package_dir() / "planning").glob("_kernels.grow-*.nbi"))


def _compile_running(folder: Path) -> bool:
    for lock in folder.glob("kinoplan-jit-warming-*"):
        try:
            pid = int(lock.read_text())
            return b"kinoplan.warmup" in Path(f"/proc/{pid}/cmdline").read_bytes()
        except (ValueError, OSError):
            return False
    return False


def adopt_numba_cache(folder: Path) -> int:
    """Copy the Numba cache of kinoplan's sources from ``folder`` (a ``NUMBA_CACHE_DIR``)
    into this process's cache, function by function where it has no index yet: the data
    files first, the index last, each through a temporary name. Returns how many."""
    from numba.core.caching import _CacheLocator

    copied = 0
    for source_dir in {p.parent for p in _package_dir().rglob("*.py")}:
        src = folder / _CacheLocator.get_suitable_cache_subpath(str(source_dir / "any.py"))
        if not src.is_dir():
            continue
        dst = _own_cache_dir(source_dir)
        dst.mkdir(parents=True, exist_ok=True)
        for index in src.glob("*.nbi"):
            stem = index.name[: -len("nbi")]  # "<module>.<function>-<line>.py311."
            data = list(src.glob(f"{stem}*.nbc"))
            if (dst / index.name).exists() or any((dst / d.name).exists() for d in data):
                continue
            for path in [*data, index]:
                tmp = dst / f".{path.name}.adopting"
                shutil.copyfile(path, tmp)
                os.replace(tmp, dst / path.name)
            copied += 1
    return copied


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
