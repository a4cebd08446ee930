"""tests/session_cache.py: the session's adoption of the background compile's Numba cache.
A function's files are copied only where this process's cache has none of them."""

import os
from pathlib import Path

from numba.core.caching import _CacheLocator

import kinoplan.planning
from session_cache import adopt_numba_cache, cache_dirs


def test_adopts_only_functions_the_own_cache_lacks(tmp_path):
    sub = "planning_0123"
    src = tmp_path / "compiled" / sub
    src.mkdir(parents=True)
    for name in ("new", "had", "half"):
        (src / f"_kernels.{name}-1.py311.nbi").write_text(f"index {name}")
        (src / f"_kernels.{name}-1.py311.1.nbc").write_text(f"data {name}")
    (src / "_kernels.new-1.py311.2.nbc").write_text("data new 2")
    dst = tmp_path / "own"
    dst.mkdir()
    (dst / "_kernels.had-1.py311.nbi").write_text("own index")
    (dst / "_kernels.half-1.py311.1.nbc").write_text("own data")  # a compile of its own under way

    assert adopt_numba_cache(tmp_path / "compiled", [(sub, dst), ("world_4567", tmp_path / "absent")]) == 1
    files = {p.name: p.read_text() for p in dst.iterdir()}
    assert files == {
        "_kernels.new-1.py311.nbi": "index new",
        "_kernels.new-1.py311.1.nbc": "data new",
        "_kernels.new-1.py311.2.nbc": "data new 2",
        "_kernels.had-1.py311.nbi": "own index",
        "_kernels.half-1.py311.1.nbc": "own data",
    }
    assert not (tmp_path / "absent").exists()


def test_the_kernel_folders_map_to_where_numba_caches_them():
    planning = Path(kinoplan.planning.__file__).parent
    dirs = dict(cache_dirs())
    sub = _CacheLocator.get_suitable_cache_subpath(str(planning / "_kernels.py"))
    assert sub.startswith("planning_")
    own = os.environ.get("NUMBA_CACHE_DIR")
    assert dirs[sub] == (Path(own) / sub if own else planning / "__pycache__")  # (a writable checkout)
    assert {s.split("_")[0] for s in dirs} >= {"dynamics", "world", "planning", "kinoplan"}
