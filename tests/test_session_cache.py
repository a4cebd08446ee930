"""tests/session_cache.py: the session's adoption of the background compile's Numba cache: a function's files
are copied only where this process's cache has none of them, the index last."""

from pathlib import Path

from numba.core.caching import _CacheLocator

from session_cache import adopt_numba_cache, own_cache_dir, package_dir


def test_adopts_only_functions_the_own_cache_lacks(tmp_path, monkeypatch):
    own = tmp_path / "own"
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(own))
    planning = package_dir() / "planning"
    src = tmp_path / "compiled" / _CacheLocator.get_suitable_cache_subpath(str(planning / "any.py"))
    src.mkdir(parents=True)
    for name in ("new", "had", "half"):
        (src / f"_kernels.{name}-1.py311.nbi").write_text(f"index {name}")
        (src / f"_kernels.{name}-1.py311.1.nbc").write_text(f"data {name}")
    (src / "_kernels.new-1.py311.2.nbc").write_text("data new 2")
    dst = own_cache_dir(planning)
    assert dst.parent == own
    dst.mkdir(parents=True)
    (dst / "_kernels.had-1.py311.nbi").write_text("own index")
    (dst / "_kernels.half-1.py311.1.nbc").write_text("own data")  # a compile of its own under way

    assert adopt_numba_cache(tmp_path / "compiled") == 1
    files = {p.name: p.read_text() for p in Path(dst).iterdir()}
    assert files == {
        "_kernels.new-1.py311.nbi": "index new",
        "_kernels.new-1.py311.1.nbc": "data new",
        "_kernels.new-1.py311.2.nbc": "data new 2",
        "_kernels.had-1.py311.nbi": "own index",
        "_kernels.half-1.py311.1.nbc": "own data",
    }
