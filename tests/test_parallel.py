"""fan_out's local workers: one thread each, the caller's own environment and threads untouched."""

import os

import pytest

from rp1m_bench.parallel import THREAD_VARS, fan_out


def threads_seen(_: int) -> tuple[str | None, int]:
    import torch

    return os.environ.get("OMP_NUM_THREADS"), torch.get_num_threads()


@pytest.fixture
def no_thread_vars(monkeypatch):
    for var in THREAD_VARS:
        monkeypatch.delenv(var, raising=False)


def test_workers_get_one_thread_and_the_caller_keeps_its_environment(no_thread_vars):
    import torch

    before = torch.get_num_threads()
    seen = dict(fan_out(threads_seen, {"a": (0,), "b": (1,)}, workers=2))
    assert seen == {"a": ("1", 1), "b": ("1", 1)}
    assert not any(var in os.environ for var in THREAD_VARS)
    assert torch.get_num_threads() == before


def test_a_thread_count_the_user_set_is_kept(no_thread_vars, monkeypatch):
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    seen = dict(fan_out(threads_seen, {"a": (0,), "b": (1,)}, workers=2))
    assert seen == {"a": ("2", 2), "b": ("2", 2)}
    assert os.environ["OMP_NUM_THREADS"] == "2"


def test_one_worker_runs_in_this_process_with_its_threads(no_thread_vars):
    import torch

    assert dict(fan_out(threads_seen, {"a": (0,)}, workers=2)) == {"a": (None, torch.get_num_threads())}
