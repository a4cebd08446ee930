"""Test-session set-up: always compile the kernels (a cold cache would otherwise make this
process run them as plain Python, see kinoplan._jit). Subprocess tests that want the
plain-Python path set KINOPLAN_DISABLE_JIT=1 themselves."""

import os

os.environ["KINOPLAN_JIT"] = "1"
os.environ.setdefault("KINOPLAN_NO_BACKGROUND_WARMUP", "1")
