"""The numeric platform of this machine: what decides the last bits of the graph's floats.

The same code gives results differing in the last bits on two CPU families, because two libraries
pick their kernels by the CPU at load time:

- OpenBLAS (numpy's bundled scipy-openblas, built DYNAMIC_ARCH) picks a core (Haswell, SkylakeX, ...);
  each core's kernels order and fuse the multiply-adds their own way. The driver's velocity slope
  ``w.dot(rows)`` is a dgemv: on the fixture's constant positions at cycle 2 (w = [-a, 0, a]) the
  SkylakeX core returns the rounding error of a*x in the last three channels (an FMA), the Haswell
  core exactly 0.0.
- numpy dispatches its ufuncs (tanh, exp, ...) to SIMD implementations by the CPU's features
  (AVX-512 SKX vs AVX2+FMA3).

A recording verified bit for bit against today's nodes must therefore come from the same numeric
platform: ``<machine>-<simd>-<blas core>``, e.g. ``x86_64-avx2-haswell``. Run as a script it prints
that name (the fixture recorder names its file with it). ``pre_runtime_fixture`` finds the recording of
this platform in tests/fixtures (README there: how each one was made).
"""
from __future__ import annotations

import ctypes
import glob
import os
import platform
from pathlib import Path

import numpy as np

FIXTURES = Path(__file__).resolve().parent / "fixtures"
RECORD_COMMAND = "bash tests/fixtures/record_pre_runtime.sh"


def simd_level() -> str:
    """numpy's SIMD level at run time: ``avx512`` (AVX512F + the SKX group), ``avx2`` (AVX2 + FMA3),
    ``sse`` on older x86; ``sve`` / ``asimd`` on Arm; else ``baseline``."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as f
    except ImportError:                      # numpy < 2
        from numpy.core._multiarray_umath import __cpu_features__ as f
    if f.get("AVX512F") and f.get("AVX512_SKX"):
        return "avx512"
    if f.get("AVX2") and f.get("FMA3"):
        return "avx2"
    if f.get("SSE2"):
        return "sse"
    if f.get("SVE"):
        return "sve"
    if f.get("ASIMD") or f.get("NEON"):
        return "asimd"
    return "baseline"


def _openblas_libraries() -> list:
    """numpy's bundled OpenBLAS shared libraries (the wheel's numpy.libs / .dylibs)."""
    root = os.path.dirname(np.__file__)
    found = []
    for d in (os.path.join(root, "..", "numpy.libs"), os.path.join(root, ".dylibs")):
        found += sorted(glob.glob(os.path.join(d, "lib*openblas*")))
    return found


def blas_core() -> str:
    """The core OpenBLAS chose on this CPU (lower case: ``haswell``, ``skylakex``, ``zen``...; after an
    OPENBLAS_CORETYPE in the environment, the one it names), ``unknown-blas`` if it cannot be read."""
    for path in _openblas_libraries():
        try:
            lib = ctypes.CDLL(path)          # already loaded by numpy: the same handle, the same core
        except OSError:
            continue
        for symbol in ("scipy_openblas_get_corename64_", "scipy_openblas_get_corename", "openblas_get_corename64_",
                       "openblas_get_corename"):
            fn = getattr(lib, symbol, None)
            if fn is not None:
                fn.restype = ctypes.c_char_p
                name = fn()
                if name:
                    return name.decode().strip().lower()
    return "unknown-blas"


def numeric_platform() -> str:
    """``<machine>-<simd>-<blas core>``, e.g. ``x86_64-avx2-haswell``."""
    machine = platform.machine().lower().replace("amd64", "x86_64") or "unknown"
    return f"{machine}-{simd_level()}-{blas_core()}"


def pre_runtime_fixture() -> Path:
    """tests/fixtures/walk_2steps_pre_runtime.<platform>.mcap of this machine's numeric platform. None
    recorded here: the calling test fails (not skips), naming the platform and the command recording one."""
    name = numeric_platform()
    fixture = FIXTURES / f"walk_2steps_pre_runtime.{name}.mcap"
    if not fixture.is_file():
        import pytest
        have = ", ".join(sorted(p.name for p in FIXTURES.glob("walk_2steps_pre_runtime.*.mcap"))) or "none"
        pytest.fail(f"no pre-runtime recording for this machine's numeric platform {name!r} (looked for "
                    f"tests/fixtures/{fixture.name}; there are: {have}). The last bits of the floats differ between "
                    f"platforms, so a recording made on another one cannot be verified bit for bit here. Record one "
                    f"on this machine with `{RECORD_COMMAND}` (tests/fixtures/README) and commit it.", pytrace=False)
    return fixture


if __name__ == "__main__":
    print(numeric_platform())
