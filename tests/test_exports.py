"""Every subpackage names its public API in ``__all__``; every name there resolves, and
importing a subpackage loads no optional extra (nor, for the lazy ones, Numba)."""

import importlib
import json
import subprocess
import sys

import pytest

#: Subpackages that import with the core dependencies alone.
CORE = ["kinoplan", "kinoplan.dynamics", "kinoplan.world", "kinoplan.planning", "kinoplan.tracking",
        "kinoplan.online", "kinoplan.sim", "kinoplan.ros", "kinoplan.recording", "kinoplan.viz",
        "kinoplan.experiments"]  # fmt: skip
#: Subpackages whose import needs their extra (they say so in their docstring).
WITH_EXTRA = {"kinoplan.gym": "gymnasium", "kinoplan.physics": "mujoco"}

#: Namespaces that load their names on first use.
LAZY = {"kinoplan", "kinoplan.dynamics", "kinoplan.planning", "kinoplan.ros", "kinoplan.experiments"}

EXTRAS = ["matplotlib", "mujoco", "gymnasium", "rospy", "foxglove", "mcap", "dask", "distributed", "pyrvo", "tqdm"]


@pytest.mark.parametrize("name", CORE + sorted(WITH_EXTRA))
def test_all_names_resolve(name):
    if name in WITH_EXTRA:
        pytest.importorskip(WITH_EXTRA[name], reason=f"{name} needs the {WITH_EXTRA[name]} extra")
    package = importlib.import_module(name)
    names = package.__all__
    assert names and len(set(names)) == len(names)
    missing = [n for n in names if n != "__version__" and getattr(package, n, None) is None]
    assert not missing, missing
    assert set(names) <= set(dir(package))


@pytest.mark.parametrize("name", CORE)
def test_import_loads_no_extra(name):
    code = f"import sys, json, {name}; print(json.dumps(sorted(m for m in {EXTRAS + ['numba']!r} if m in sys.modules)))"
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    loaded = set(json.loads(run.stdout))
    # Numba is a core dependency, but the lazy namespaces promise not to load it on import
    # (``import kinoplan`` stays fast); the others use compiled code at once.
    allowed = set() if name in LAZY else {"numba"}
    assert loaded <= allowed, f"import {name} loaded {sorted(loaded - allowed)}"
