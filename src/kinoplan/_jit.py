"""Optional Numba compilation for the planner's inner loops.

The hot loops (RRT* iterations, one-edge steering and collision) are written as plain
scalar Python over numpy arrays, in the subset that Numba compiles. Compiled, they are
cached on disk and run without the GIL (so the 60 Hz control loop keeps time beside a
planner thread); as ordinary Python the very same code gives identical results, slower
(a 75-node plan takes ~0.15 s instead of ~1 ms).

``KINOPLAN_JIT`` chooses:

* ``auto`` (default): compile when the on-disk cache is warm. On a cold cache (the first
  run after installing or changing kinoplan) compiling everything takes ~30 s, too long
  for the first plan on match day; so this process runs the kernels as Python and starts
  one background process (``python -m kinoplan.warmup``) that compiles and caches them.
  Every later process then loads compiled code in well under a second.
* ``1``: always compile (what the test suite and benchmarks use).
* ``0``: never compile. ``KINOPLAN_DISABLE_JIT=1`` and Numba's ``NUMBA_DISABLE_JIT=1``
  mean the same.

``njit(refcounts=False)`` compiles a function, and every function it calls, without
Numba's reference-counting runtime: no array may be created inside (Numba refuses to
compile an allocation), and in exchange no call increments and decrements the count of
each array it is passed (every field of a record). The planner's loop
(:func:`kinoplan.planning._kernels.grow`) runs this way, its work arrays preallocated.

Warmth is recorded by a marker file named after the kinoplan version and a hash of the
compiled sources, next to Numba's cache (``NUMBA_CACHE_DIR`` if set, else the package's
``__pycache__``, else ``~/.cache/kinoplan``), so editing a kernel makes the cache cold
again. ``KINOPLAN_NO_BACKGROUND_WARMUP=1`` stops the background compile.

``KINOPLAN_PHASES=1`` builds the planner's loop with time stamps between its phases
(:func:`stamp`; read by ``kinoplan bench phases``). Such a build is never cached: the
disk cache is keyed on the sources, not on this switch, so it would otherwise hand the
stamped machine code to ordinary runs (or the plain code to a profile).
"""

from __future__ import annotations

import hashlib
import os
import struct
import subprocess
import sys
import time
from pathlib import Path

from . import __version__

__all__ = [
    "COLD_CACHE",
    "JIT_ENABLED",
    "PHASES",
    "bits_float",
    "ensure_warming",
    "float_bits",
    "flush_caches",
    "mark_warm",
    "marker_path",
    "njit",
    "stamp",
]

_PACKAGE = Path(__file__).resolve().parent
#: Packages whose modules hold compiled kernels (their sources key the cache marker).
_KERNEL_DIRS = ("dynamics", "world", "planning")
#: Top-level modules with compiled leaves (also keying the marker).
_KERNEL_FILES = ("_cubic.py", "_poly.py")
#: Don't start another background compile while one younger than this is running [s].
_WARMING_GRACE = 600.0


def _mode() -> str:
    if os.environ.get("KINOPLAN_DISABLE_JIT", "0") not in ("", "0"):
        return "0"
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        return "0"
    mode = os.environ.get("KINOPLAN_JIT", "auto").strip().lower()
    return {"on": "1", "true": "1", "off": "0", "false": "0"}.get(mode, mode)


def _source_digest() -> str:
    h = hashlib.sha1()
    for sub in _KERNEL_DIRS:
        for path in sorted((_PACKAGE / sub).glob("*.py")):
            h.update(path.name.encode())
            h.update(path.read_bytes())
    for name in _KERNEL_FILES:
        h.update((_PACKAGE / name).read_bytes())
    h.update(Path(__file__).read_bytes())
    return h.hexdigest()[:16]


def _marker_dirs() -> list[Path]:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return [Path(os.environ["NUMBA_CACHE_DIR"])]
    return [_PACKAGE / "__pycache__", Path.home() / ".cache" / "kinoplan"]


def marker_path(kind: str = "warm") -> Path | None:
    """Where the marker of ``kind`` ("warm" or "warming") lives: the first usable folder."""
    name = f"kinoplan-jit-{kind}-{__version__}-{_source_digest()}"
    for folder in _marker_dirs():
        if (folder / name).exists():
            return folder / name
    for folder in _marker_dirs():
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(folder, os.W_OK):
            return folder / name
    return None


def mark_warm() -> None:
    """Record that the compiled cache is complete (called by :mod:`kinoplan.warmup`).

    The warm markers of this version's other sources (edited kernels) are removed: the
    cache now holds this code, so going back to those sources must find it cold (and
    :mod:`kinoplan.warmup` flush it). Other versions' markers stay: a read-only install
    shares the marker folder but not the Numba cache.
    """
    path = marker_path("warm")
    if path is not None:
        path.write_text(time.strftime("%Y-%m-%d %H:%M:%S"))
        for other in path.parent.glob(f"kinoplan-jit-warm-{__version__}-*"):
            if other != path:
                other.unlink(missing_ok=True)
    warming = marker_path("warming")
    if warming is not None and warming.exists():
        warming.unlink(missing_ok=True)


def flush_caches(modules) -> int:
    """Empty the on-disk cache of every compiled function in ``modules``, so that each
    compiles afresh at its next call; returns how many there were.

    Numba checks a cached function against its own source file only. A function whose
    callee lives in another file (``planning._kernels`` inlines ``_poly``,
    ``dynamics`` and ``world``) would keep loading the machine code of the old callee
    after that file changed, so :mod:`kinoplan.warmup` calls this whenever the kernel
    sources differ from the ones the cache was marked warm for.
    """
    flushed = 0
    for module in modules:
        for value in list(vars(module).values()):
            # A Numba dispatcher (it has py_func) and its disk cache (private, no public API).
            flush = getattr(getattr(value, "_cache", None), "flush", None)
            if callable(getattr(value, "py_func", None)) and callable(flush):
                flush()
                flushed += 1
    return flushed


def _identity(*args, **kwargs):
    if len(args) == 1 and callable(args[0]):
        return args[0]
    return lambda f: f


def stamp() -> int:
    """A time stamp in ticks: the processor's cycle counter where compiled
    (``llvm.readcyclecounter``; ticks per second vary by machine, so callers calibrate),
    ``time.perf_counter_ns`` as Python."""
    return time.perf_counter_ns()


def _float_bits_py(x: float) -> int:
    """The IEEE 754 bits of the double ``x`` as a signed 64-bit integer (a reinterpretation,
    not a conversion; compiled, one register move)."""
    return struct.unpack("<q", struct.pack("<d", x))[0]


def _bits_float_py(i: int) -> float:
    """The double whose IEEE 754 bits are the signed 64-bit integer ``i`` (the inverse of
    :func:`float_bits`)."""
    return struct.unpack("<d", struct.pack("<q", i))[0]


float_bits = _float_bits_py
bits_float = _bits_float_py


#: Whether the planner's loop stamps its phases (``KINOPLAN_PHASES``; a compile-time
#: constant of the kernels, so the ordinary build carries no stamp).
PHASES = os.environ.get("KINOPLAN_PHASES", "0") not in ("", "0")
JIT_ENABLED = False
COLD_CACHE = False
njit = _identity
_MODE = _mode()
if PHASES and _MODE == "auto":
    _MODE = "1"  # a profile measures compiled code; and its build is not cached anyway
if _MODE != "0":
    try:
        # Lazy import: KINOPLAN_JIT=0 runs without importing Numba.
        import numba as _numba
    except ImportError:  # pragma: no cover - exercised only where numba is absent
        _numba = None  # type: ignore[assignment]  # "no numba" is this module's None
    if _numba is not None:
        if _MODE == "auto":
            warm = marker_path("warm")
            COLD_CACHE = warm is None or not warm.exists()
        if not COLD_CACHE:
            # Numba's (private) switch for its reference-counting runtime; checked, so a
            # Numba without it compiles the same code with reference counts.
            try:
                from numba.core.cpu import CPUTargetOptions as _options

                _HAS_NRT_SWITCH = hasattr(_options, "_nrt")
            except ImportError:  # pragma: no cover - a Numba that moved its options
                _HAS_NRT_SWITCH = False

            def njit(*args, **kwargs):
                kwargs.setdefault("cache", not PHASES)
                kwargs.setdefault("nogil", True)
                kwargs.setdefault("error_model", "numpy")
                if not kwargs.pop("refcounts", True) and _HAS_NRT_SWITCH:
                    kwargs["_nrt"] = False
                if len(args) == 1 and callable(args[0]):
                    return _numba.njit(**kwargs)(args[0])
                return _numba.njit(*args, **kwargs)

            from llvmlite import ir as _ir
            from numba.core import types as _types
            from numba.core.extending import intrinsic as _intrinsic

            @_intrinsic
            def _cycles(typingctx):
                def codegen(context, builder, signature, args):
                    fnty = _ir.FunctionType(_ir.IntType(64), [])
                    return builder.call(builder.module.declare_intrinsic("llvm.readcyclecounter", fnty=fnty), [])

                return _types.int64(), codegen

            @_intrinsic
            def _bitcast_to_int(typingctx, x):
                def codegen(context, builder, signature, args):
                    return builder.bitcast(args[0], _ir.IntType(64))

                return _types.int64(_types.float64), codegen

            @_intrinsic
            def _bitcast_to_float(typingctx, i):
                def codegen(context, builder, signature, args):
                    return builder.bitcast(args[0], _ir.DoubleType())

                return _types.float64(_types.int64), codegen

            _python_stamp = stamp

            @njit(inline="always", refcounts=False)
            def float_bits(x: float) -> int:  # the compiled twins of the Python ones
                return _bitcast_to_int(float(x))  # type: ignore[call-arg]

            @njit(inline="always", refcounts=False)
            def bits_float(i: int) -> float:
                return _bitcast_to_float(i)  # type: ignore[call-arg]

            float_bits.__doc__ = _float_bits_py.__doc__
            bits_float.__doc__ = _bits_float_py.__doc__

            @njit(inline="always", refcounts=False)
            def stamp() -> int:  # the compiled twin of the Python one
                return _cycles()  # type: ignore[call-arg]  # Numba passes the typing context

            stamp.__doc__ = _python_stamp.__doc__
            JIT_ENABLED = True

_warming_started = False


def ensure_warming() -> None:
    """On a cold cache, start (once) the background process that compiles the kernels."""
    global _warming_started
    if not COLD_CACHE or _warming_started or os.environ.get("KINOPLAN_NO_BACKGROUND_WARMUP", "0") not in ("", "0"):
        return
    _warming_started = True
    lock = marker_path("warming")
    if lock is None:
        return
    if lock.exists() and time.time() - lock.stat().st_mtime < _WARMING_GRACE:
        return  # another process is compiling already
    lock.write_text(str(os.getpid()))
    env = dict(os.environ, KINOPLAN_JIT="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "kinoplan.warmup", "--background"],
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    lock.write_text(str(proc.pid))  # the compiling process, for whoever must wait for it or stop it
