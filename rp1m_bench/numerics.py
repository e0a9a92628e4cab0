"""The numeric paths a process computes with, and the pin that makes them one on x86-64 CPUs.

OpenBLAS picks its kernels by CPU at load time (AVX-512 ones where the CPU has them) and numpy
dispatches its loops likewise. A kernel change moves the last bits of an IK solve or a tracker
gain, the expert's contact-rich rollouts amplify them, and the same collection on two CPU kinds
made two datasets (README, "dataset"), while MuJoCo's physics alone reproduced. `portable` pins
both libraries to their AVX2 paths, which every x86-64 CPU with AVX2 and FMA has. They are read
when the libraries load, so the pin applies to worker processes started with `worker_env`.
"""

from __future__ import annotations

import os
import platform
from functools import lru_cache
from pathlib import Path

from rp1m_bench.errors import Rp1mError

MODES = ("portable", "native")
NUMPY_AVX512 = "AVX512F AVX512CD AVX512_KNL AVX512_KNM AVX512_SKX AVX512_CLX AVX512_CNL AVX512_ICL AVX512_SPR"
PORTABLE_ENV = {"OPENBLAS_CORETYPE": "Haswell", "NPY_DISABLE_CPU_FEATURES": NUMPY_AVX512}


def check_mode(mode: str) -> str:
    if mode not in MODES:
        raise Rp1mError(f"--numerics must be one of {', '.join(MODES)}, got {mode!r}")
    return mode


def cpu_flags() -> set[str]:
    """The CPU's feature flags as Linux lists them (empty where /proc/cpuinfo is not there)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return set()
    line = next((line for line in text.splitlines() if line.startswith("flags")), "")
    return set(line.partition(":")[2].split())


def pinnable() -> bool:
    """Whether the AVX2 pin applies here: an x86-64 CPU with AVX2 and FMA."""
    return platform.machine().lower() in ("x86_64", "amd64") and {"avx2", "fma"} <= cpu_flags()


def pinned(label: str) -> bool:
    """Whether an `in_use` label is the pin's: OpenBLAS's Haswell kernels as the only BLAS (at least
    one), numpy's AVX2 loops."""
    *blas, loops = label.split() or [""]
    return loops == "numpy:AVX2" and bool(blas) and all(p == "openblas:Haswell" for p in blas)


def worker_env(mode: str, remote: bool = False) -> dict[str, str]:
    """The environment variables worker processes need for `mode`: under "portable" the AVX2 pin
    where it applies and this process does not already compute with it (an AVX2 CPU's native
    paths are the pin's), always for `remote` workers (Ray: other machines, whatever this one is);
    none under "native"."""
    if check_mode(mode) == "native" or not (remote or (pinnable() and not pinned(in_use()))):
        return {}
    if os.environ.get("NPY_ENABLE_CPU_FEATURES"):  # numpy refuses to start with both set
        raise Rp1mError("NPY_ENABLE_CPU_FEATURES is set, and --numerics portable sets NPY_DISABLE_CPU_FEATURES: "
                        "unset it, or collect with --numerics native")
    return dict(PORTABLE_ENV)


@lru_cache(maxsize=1)
def in_use() -> str:
    """This process's numeric paths, e.g. "openblas:Haswell numpy:AVX2": each OpenBLAS's kernels
    and the widest SIMD numpy dispatches to. Episodes and expert caches record it."""
    import scipy.linalg  # noqa: F401  (loads scipy's own OpenBLAS, so that both are listed)
    try:
        from numpy._core._multiarray_umath import __cpu_features__
    except ImportError:  # numpy 1.x
        from numpy.core._multiarray_umath import __cpu_features__
    from threadpoolctl import threadpool_info

    blas = sorted(f"{i.get('internal_api')}:{i.get('architecture')}" for i in threadpool_info()
                  if i.get("user_api") == "blas")  # OpenBLAS, and MKL or BLIS where they are loaded
    on = {k for k, v in __cpu_features__.items() if v}
    widest = next((name for name, probe in (("AVX512", "AVX512F"), ("AVX2", "AVX2"), ("SSE4.2", "SSE42"),
                                            ("NEON", "NEON")) if probe in on), "baseline")
    return " ".join([*blas, f"numpy:{widest}"])
