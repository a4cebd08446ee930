"""The test session's use of the background-compile test's Numba cache (tests/conftest.py):
whether this process's cache is cold, and the copy."""

import inspect
import os
import shutil
from pathlib import Path


def cache_dirs() -> list[tuple[str, Path]]:
    """For each folder of kernel sources: the sub-folder a ``NUMBA_CACHE_DIR`` gives it,
    and the folder this process's Numba caches it in (as its dispatchers found it:
    ``__pycache__`` beside the sources, or elsewhere where that is not writable)."""
    from numba.core.caching import _CacheLocator

    from kinoplan.warmup import _kernel_modules

    dirs = {}
    for module in _kernel_modules():
        for value in vars(module).values():
            own = getattr(getattr(value, "_cache", None), "_cache_path", None)  # (Numba-private)
            if own and callable(getattr(value, "py_func", None)):
                sub = _CacheLocator.get_suitable_cache_subpath(os.path.abspath(inspect.getfile(value.py_func)))
                dirs[sub] = Path(own)
    return sorted(dirs.items())


def own_cache_is_cold() -> bool:
    """No compiled planner loop in this process's cache yet."""
    from kinoplan.planning import _kernels

    own = getattr(getattr(_kernels.grow, "_cache", None), "_cache_path", None)  # None: not compiled
    return own is not None and not any(Path(own).glob("_kernels.grow-*.nbi"))


def adopt_numba_cache(folder: Path, dirs: list[tuple[str, Path]] | None = None) -> int:
    """Copy the Numba cache in ``folder`` (a ``NUMBA_CACHE_DIR``) into this process's
    (``dirs``: :func:`cache_dirs`), function by function where it has no index yet: the
    data files first, the index last, each through a temporary name. Returns how many
    functions were copied."""
    copied = 0
    for sub, dst in cache_dirs() if dirs is None else dirs:
        src = folder / sub
        if not src.is_dir():
            continue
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
