"""Lazy public namespaces: a package names its exports, and each loads on first use.

``import kinoplan`` and ``import kinoplan.planning`` must stay fast and must not load
Numba-compiled kernels, plotting libraries or optional extras until a name that needs
them is used (PEP 562 module ``__getattr__``).
"""

from __future__ import annotations

import importlib
import sys

TYPE_CHECKING = False  # not typing's: importing typing would cost `import kinoplan` ~5 ms
if TYPE_CHECKING:
    from collections.abc import Callable
    from typing import Any

__all__ = ["lazy_namespace"]


def lazy_namespace(package: str, exports: dict[str, str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """``__getattr__`` and ``__dir__`` for ``package`` whose public ``name`` lives in the
    module ``exports[name]``; a loaded name is cached in the package's namespace.

    Examples
    --------
    >>> getattr_, dir_ = lazy_namespace("kinoplan", {"Field": "kinoplan.world.field"})
    >>> getattr_("Field").__name__, dir_()
    ('Field', ['Field'])
    """

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(exports)

    return __getattr__, __dir__
