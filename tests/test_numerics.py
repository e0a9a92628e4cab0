"""The numeric paths a process computes with, and the AVX2 pin collection starts its workers with."""

import os

import pytest

from rp1m_bench import numerics
from rp1m_bench.errors import Rp1mError
from rp1m_bench.parallel import fan_out

x86_avx2 = pytest.mark.skipif(not numerics.pinnable(), reason="the AVX2 pin is for x86-64 CPUs with AVX2 and FMA")


def seen(_: int) -> tuple[int, str]:
    return os.getpid(), numerics.in_use()


def in_a_worker(env: dict) -> tuple[int, str]:
    return next(iter(dict(fan_out(seen, {"a": (0,)}, workers=1, env=env)).values()))


@x86_avx2
def test_the_label_reads_the_kernels_a_process_loaded():
    """Another OpenBLAS kernel set in a worker shows in its label (both OpenBLAS builds: numpy's, scipy's)."""
    pid, label = in_a_worker({"OPENBLAS_CORETYPE": "Sandybridge"})
    assert pid != os.getpid()
    blas = label.split()[:-1]
    assert len(blas) == 2 and all(part == "openblas:Sandybridge" for part in blas)
    assert not numerics.pinned(label)


@x86_avx2
def test_a_worker_started_with_the_pin_computes_with_it(monkeypatch):
    """Where the caller's paths are others (here: OpenBLAS's Sandybridge kernels and numpy without AVX2,
    as an AVX-512 CPU's would be), a worker started with the pin computes with the pin's."""
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Sandybridge")
    monkeypatch.setenv("NPY_DISABLE_CPU_FEATURES", "AVX2 FMA3 " + numerics.NUMPY_AVX512)
    _, other = in_a_worker({"RP1M_TEST_WORKER": "1"})  # any variable: a worker process, not this one
    assert not numerics.pinned(other) and "numpy:AVX2" not in other, other
    _, label = in_a_worker(numerics.PORTABLE_ENV)
    assert numerics.pinned(label), label


def test_the_pin_is_asked_for_only_where_this_process_lacks_it(monkeypatch):
    monkeypatch.setattr(numerics, "pinnable", lambda: True)
    monkeypatch.setattr(numerics, "in_use", lambda: "openblas:SkylakeX openblas:SkylakeX numpy:AVX512")
    assert numerics.worker_env("portable") == numerics.PORTABLE_ENV
    assert numerics.worker_env("native") == {}
    monkeypatch.setattr(numerics, "in_use", lambda: "openblas:Haswell openblas:Haswell numpy:AVX2")
    assert numerics.worker_env("portable") == {}  # an AVX2 CPU's own paths are the pin's
    monkeypatch.setattr(numerics, "pinnable", lambda: False)
    monkeypatch.setattr(numerics, "in_use", lambda: "openblas:neoversen1 numpy:NEON")
    assert numerics.worker_env("portable") == {}  # an ARM CPU: nothing to pin
    assert numerics.worker_env("portable", remote=True) == numerics.PORTABLE_ENV  # Ray: other machines
    with pytest.raises(Rp1mError, match="--numerics must be one of portable, native, got 'fast'"):
        numerics.worker_env("fast")
    monkeypatch.setenv("NPY_ENABLE_CPU_FEATURES", "AVX2")
    with pytest.raises(Rp1mError, match="NPY_ENABLE_CPU_FEATURES"):
        numerics.worker_env("portable", remote=True)


def test_pinned_labels():
    assert numerics.pinned("openblas:Haswell openblas:Haswell numpy:AVX2")
    assert not numerics.pinned("openblas:Haswell openblas:SkylakeX numpy:AVX2")
    assert not numerics.pinned("openblas:Haswell numpy:AVX512")
    assert not numerics.pinned("numpy:AVX2") and not numerics.pinned("")  # no OpenBLAS: MKL's or none
    assert not numerics.pinned("mkl:None openblas:Haswell numpy:AVX2")
