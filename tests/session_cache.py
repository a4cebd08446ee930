"""The test session's use of the background-compile test's Numba cache (tests/conftest.py):
whether this process's cache is cold, whether that compile still runs, and the copy."""

import os
import shutil
from pathlib import Path


def package_dir() -> Path:
    import kinoplan

    return Path(os.path.abspath(kinoplan.__file__)).parent  # (as Numba names the sources)


def own_cache_dir(source_dir: Path) -> Path:
    """Where this process's Numba keeps the cache of the sources in ``source_dir``."""
    from numba.core.caching import _CacheLocator

    own = os.environ.get("NUMBA_CACHE_DIR")
    if own:
        return Path(own) / _CacheLocator.get_suitable_cache_subpath(str(source_dir / "any.py"))
    return source_dir / "__pycache__"


def own_cache_is_cold() -> bool:
    """No compiled planner loop in this process's cache yet."""
    return not any(own_cache_dir(package_dir() / "planning").glob("_kernels.grow-*.nbi"))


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


def adopt_numba_cache(folder: Path) -> int:
    """Copy the Numba cache of kinoplan's sources from ``folder`` (a ``NUMBA_CACHE_DIR``)
    into this process's cache, function by function where it has no index yet: the data
    files first, the index last, each through a temporary name. Returns how many."""
    from numba.core.caching import _CacheLocator

    copied = 0
    for source_dir in {p.parent for p in package_dir().rglob("*.py")}:
        src = folder / _CacheLocator.get_suitable_cache_subpath(str(source_dir / "any.py"))
        if not src.is_dir():
            continue
        dst = own_cache_dir(source_dir)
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
