"""The distributed path: collection and evaluation as Ray tasks on a local Ray instance give the
same episodes and scores as local worker processes (episodes are seeded by song, not by worker)."""

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import write_midi

ray = pytest.importorskip("ray", reason="Ray is a test dependency: scripts/bootstrap.sh installs it")

from rp1m_bench.dataset import collect, episodes_table  # noqa: E402
from rp1m_bench.evaluation import evaluate  # noqa: E402

SONGS = [f"midi:tune{i}#0" for i in range(3)]


@pytest.fixture(scope="module")
def songs_dir(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("midi")
    for i in range(3):
        write_midi(root / f"tune{i}.mid", [(60 + i + k % 5, 0.4 * k, 0.4 * k + 0.35) for k in range(10)])
    return root


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield "local"  # fan_out's ray.init(ignore_reinit_error=True) joins this instance
    ray.shutdown()


def _frames(root: Path) -> dict:
    table = pq.read_table(sorted((root / "data").rglob("*.parquet"))[0]).to_pandas()
    return {k: np.stack(table[k].to_numpy()) for k in ("action", "executed_action", "observation.state")}


def test_collect_and_eval_through_ray_match_worker_processes(songs_dir, tmp_path, local_ray):
    local = evaluate("random", SONGS, seed=3, workers=2, midi_dir=songs_dir, progress=False)
    remote = evaluate("random", SONGS, seed=3, midi_dir=songs_dir, progress=False, ray_address=local_ray)
    assert [r.song for r in remote] == SONGS and not any(r.error for r in remote)
    assert [r.metrics for r in remote] == [r.metrics for r in local] and [r.seed for r in remote] == [r.seed for r in local]

    a = collect(SONGS[:2], rollouts=1, expert="expert", root=tmp_path / "a" / "rp1m", workers=2,
                midi_dir=songs_dir, progress=False, dart_noise=0.05)
    b = collect(SONGS[:2], rollouts=1, expert="expert", root=tmp_path / "b" / "rp1m", midi_dir=songs_dir,
                progress=False, dart_noise=0.05, ray_address=local_ray)
    assert not a.errors and not b.errors and a.episodes == b.episodes == 2
    ta, tb = episodes_table(a.root), episodes_table(b.root)
    assert list(ta["song_id"]) == list(tb["song_id"]) and list(ta["seed"]) == list(tb["seed"])
    assert list(ta["f1"]) == list(tb["f1"])
    fa, fb = _frames(a.root), _frames(b.root)
    for key in fa:
        np.testing.assert_array_equal(fa[key], fb[key], err_msg=key)



def test_ray_tasks_start_with_the_environment_asked_for(local_ray):
    """`fan_out(env=...)` (the AVX2 pin, `numerics.worker_env`) reaches Ray tasks through their runtime env."""
    import os

    from rp1m_bench.parallel import fan_out

    tasks = {"a": ("OPENBLAS_CORETYPE",)}
    assert dict(fan_out(os.getenv, tasks, env={"OPENBLAS_CORETYPE": "Haswell"}, ray_address=local_ray)) == {"a": "Haswell"}
