"""The import-layer contract (docs/architecture.md), checked on the source itself.

Every ``import`` of a kinoplan module anywhere in a module — at the top or inside a
function — counts. A layer may import only the layers listed for it; simulators never
import the runtime, and nothing imports a front end.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "kinoplan"

#: top-level module or subpackage -> layer
LAYER_OF = {
    "__init__": "package",
    "__main__": "front",
    "errors": "core",
    "status": "core",
    "trajectory": "core",
    "limits": "core",
    "_validation": "core",
    "_jit": "core",
    "_lazy": "core",
    "_poly": "core",
    "_cubic": "core",
    "_edges": "core",
    "warmup": "front",
    "dynamics": "kernels",
    "world": "kernels",
    "planning": "planning",
    "tracking": "control",
    "online": "runtime",
    "sim": "simulators",
    "physics": "simulators",
    "ros": "adapters",
    "recording": "adapters",
    "gym": "adapters",
    "viz": "front",
    "cli": "front",
    "experiments": "front",
}

ALLOWED = {
    "core": {"core"},
    "kernels": {"core", "kernels"},
    "planning": {"core", "kernels", "planning"},
    "control": {"core", "control"},
    "runtime": {"core", "kernels", "planning", "control", "runtime"},
    "simulators": {"core", "kernels", "simulators"},
    "adapters": {"core", "kernels", "planning", "control", "runtime", "simulators", "adapters"},
    "front": {"core", "kernels", "planning", "control", "runtime", "simulators", "adapters", "front", "package"},
    "package": set(LAYER_OF.values()),  # the lazy public namespace names everything
}


def _top(module_path: Path) -> str:
    rel = module_path.relative_to(SRC)
    return rel.parts[0].removesuffix(".py")


def _imported_tops(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    rel_parts = path.relative_to(SRC).parts
    package_depth = len(rel_parts) - 1  # directories below kinoplan/
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "kinoplan" and len(parts) > 1:
                    out.add(parts[1])
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                parts = (node.module or "").split(".")
                if parts[0] == "kinoplan":
                    if len(parts) > 1:
                        out.add(parts[1])
                    else:
                        out.update(a.name for a in node.names)
            else:
                # Relative: climb node.level - 1 packages from the module's own package.
                up = node.level - 1
                if up > package_depth:
                    continue
                base = list(rel_parts[: package_depth - up])
                target = base + (node.module.split(".") if node.module else [])
                if target:
                    out.add(target[0].removesuffix(".py"))
                else:
                    out.update(a.name for a in node.names)
    return {t for t in out if t in LAYER_OF}


MODULES = sorted(p for p in SRC.rglob("*.py") if "__pycache__" not in p.parts)


def test_every_top_level_name_has_a_layer():
    tops = {_top(p) for p in MODULES}
    assert tops <= set(LAYER_OF), sorted(tops - set(LAYER_OF))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(SRC)))
def test_imports_respect_the_layers(path):
    layer = LAYER_OF[_top(path)]
    bad = {t: LAYER_OF[t] for t in _imported_tops(path) if LAYER_OF[t] not in ALLOWED[layer]}
    assert not bad, f"{path.relative_to(SRC)} ({layer}) imports {bad}"


def test_the_checker_sees_a_violation():
    # A kernel module importing the runtime must be caught (relative, inside a function).
    src = "def f():\n    from ..online import navigator\n"
    fake = SRC / "world" / "_layer_probe.py"
    try:
        fake.write_text(src)
        assert "online" in _imported_tops(fake)
    finally:
        fake.unlink()
