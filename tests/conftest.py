"""Test-session set-up: always compile the kernels (a cold cache would otherwise make this
process run them as plain Python, see kinoplan._jit). Subprocess tests that want the
plain-Python path set KINOPLAN_DISABLE_JIT=1 themselves."""

import os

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
