"""One way to fan tasks out: local worker processes by default, Ray tasks with `ray_address`."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Callable, Iterator
from unittest import mock

from rp1m_bench.errors import Rp1mError

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def init_ray(address: str):
    """Connects to Ray (`auto`, an address, or `local` for a fresh local instance) and returns it."""
    try:
        import ray
    except ImportError as exc:
        raise Rp1mError("--ray-address needs Ray: .venv/bin/pip install 'ray[default]'") from exc
    local = address == "local"
    ray.init(address=None if local else address, ignore_reinit_error=True,
             include_dashboard=False if local else None, log_to_driver=False)
    return ray


def _worker_environment(env: dict[str, str], threads: bool):
    """Sets `env`, and one OpenMP/BLAS thread (torch reads these too) when `threads` unless the user
    set any of the counts, for processes started inside; the calling process's environment is
    restored after."""
    user_set = any(os.environ.get(var) for var in THREAD_VARS)
    return mock.patch.dict(os.environ, {**({} if user_set or not threads else dict.fromkeys(THREAD_VARS, "1")), **env})


def fan_out(fn: Callable, tasks: dict[str, tuple], workers: int | None = None,
            ray_address: str | None = None, env: dict[str, str] | None = None) -> Iterator[tuple[str, object]]:
    """Yields (key, fn(*args)) as each task finishes; a task that raises yields its exception.

    `fn` must be importable by name (it runs in other processes). Local workers get one thread
    each (OpenMP, BLAS, torch), since the workers already fill the cores; Ray gives its tasks
    one by itself (num_cpus=1). With one worker, tasks run in this process, its threads untouched,
    unless `env` (variables the workers must start with, e.g. `numerics.worker_env`) is given:
    then in one worker process.
    """
    if not tasks:
        return
    env = env or {}
    if ray_address:
        ray = init_ray(ray_address)
        remote = ray.remote(num_cpus=1, **({"runtime_env": {"env_vars": env}} if env else {}))(fn)
        refs = {remote.remote(*args): key for key, args in tasks.items()}
        pending = list(refs)
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            try:
                yield refs[done[0]], ray.get(done[0])
            except Exception as exc:  # one failed task does not stop the others
                yield refs[done[0]], exc
        return
    workers = max(1, min(workers or os.cpu_count() or 1, len(tasks)))
    if workers == 1 and not env:
        for key, args in tasks.items():
            try:
                yield key, fn(*args)
            except Exception as exc:
                yield key, exc
        return
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        with _worker_environment(env, threads=workers > 1):  # the workers start (and inherit it) on submit
            futures = {pool.submit(fn, *args): key for key, args in tasks.items()}
        for future in as_completed(futures):
            try:
                yield futures[future], future.result()
            except Exception as exc:
                yield futures[future], exc
