"""Collection into the RP1M LeRobotDataset: loading offline, metadata, resume after kill -9, errors."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import write_midi

from rp1m_bench.dataset import (
    DatasetMissing,
    collect,
    collection_info,
    data_sha256,
    episodes_above,
    episodes_table,
    open_dataset,
    song_summary,
    to_observation,
)
from rp1m_bench.dataset.frames import FrameStore, Horizons
from rp1m_bench.errors import Rp1mError
from rp1m_bench.evaluation import rollout_metrics

CLI = [str(Path(sys.executable).parent / "rp1m-bench")]


@pytest.fixture(scope="module")
def songs_dir(tmp_path_factory) -> Path:
    """Four short melodies (7.5 s, 149 steps each), so that the expert plays them in seconds."""
    root = tmp_path_factory.mktemp("midi")
    melody = [0, 2, 4, 5, 7, 5, 4, 2]
    for i in range(4):
        notes = [(60 + i + melody[k % 8], 0.5 * k, 0.5 * k + 0.45) for k in range(12)]
        write_midi(root / f"piece{i}.mid", notes)
    return root


SONGS = [f"midi:piece{i}#0" for i in range(4)]


@pytest.fixture(scope="module")
def dataset_root(songs_dir, tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("lerobot") / "rp1m"
    result = collect(SONGS[:2], rollouts=2, root=root, workers=1, midi_dir=songs_dir, progress=False)
    assert not result.errors
    return root


def test_collection_is_a_lerobot_dataset_with_rp1m_metadata(dataset_root):
    ds = open_dataset(dataset_root)
    table = episodes_table(dataset_root)
    assert ds.num_episodes == 4 == len(table)
    assert ds.num_frames == int(table["length"].sum())
    assert list(table["song_id"]) == [SONGS[0], SONGS[0], SONGS[1], SONGS[1]]
    assert set(ds.meta.tasks.index) == set(SONGS[:2])  # tasks index songs
    assert table["f1"].between(0, 1).all() and table["f1"].gt(0.3).all()  # "none" scores ~0.05 here  # the expert really plays
    assert table["seed"].nunique() == 4 and set(table["expert"]) == {"expert:noise=0.01"}
    frame = ds[0]
    assert frame["observation.state"].shape == (76,) and frame["observation.environment_state"].shape == (1068,)
    assert frame["action"].shape == (39,) and frame["fingering"].shape == (10,)
    assert ds.meta.features["action"]["names"][-1] == "sustain"
    summary = song_summary(dataset_root)
    assert summary[SONGS[0]]["episodes"] == 2
    assert summary[SONGS[0]]["f1_mean"] == pytest.approx(table["f1"][:2].mean())
    top = float(table["f1"].max())  # two rollouts of a short song can tie
    best = episodes_above(top, dataset_root)
    assert best and best == [int(i) for i, f in zip(table["episode_index"], table["f1"]) if f >= top]
    assert episodes_above(top + 1e-9, dataset_root) == []
    assert episodes_above(0.0, dataset_root, songs=[SONGS[1]]) == [2, 3]


def test_frames_replay_in_the_environment(dataset_root, songs_dir):
    """The stored actions, replayed from the stored seed, give the stored observations and keys.

    Actions are stored as float32 (lerobot's convention), so the replay differs from the float64
    original by rounding that the contact dynamics carry along: close, not bit-equal.
    """
    from rp1m_bench.env import EnvConfig, PianoEnv
    from rp1m_bench.music import load_song

    ds = open_dataset(dataset_root)
    table = episodes_table(dataset_root)
    env = PianoEnv(load_song(SONGS[1], midi_dir=songs_dir), EnvConfig())
    ep = int(table["episode_index"][2])
    start = int(ds.meta.episodes[ep]["dataset_from_index"])
    ts = env.reset(seed=int(table["seed"][2]))
    steps = int(table["length"][2])
    worst, same_keys, pressed_any = 0.0, 0, 0
    for t in range(steps):
        frame = ds[start + t]
        obs = to_observation(frame["observation.state"].numpy(), frame["observation.environment_state"].numpy())
        if t == 0:
            np.testing.assert_array_equal(obs, ts.observation.astype(np.float32))  # the same reset
        worst = max(worst, float(np.abs(obs - ts.observation).max()))
        same_keys += np.array_equal(obs[979:1067] > 0.5, ts.observation[979:1067] > 0.5)
        ts = env.step(frame["action"].numpy().astype(np.float64))
        pressed_any += env.key_activation.any()
    assert pressed_any > 0 and same_keys >= 0.95 * steps and worst < 1e-2, (worst, same_keys, steps)


def test_dart_labels_are_the_experts_clean_actions_for_the_states_it_was_in(songs_dir, tmp_path):
    """With DART the environment executes the expert's action plus noise; the dataset's `action` is
    the clean action the expert chose in that state, `executed_action` what was executed, and the
    expert is told what was executed. Replayed in process with a spy between DART and the expert.
    No expert is named: under DART the default is the noise-free `expert`, so the labels are clean."""
    from rp1m_bench.actors import DartActor, make_actor
    from rp1m_bench.music import load_song
    from rp1m_bench.play import rollout, worker_env

    root = tmp_path / "rp1m"
    result = collect(SONGS[:1], rollouts=2, root=root, workers=1, midi_dir=songs_dir,
                     progress=False, dart_noise=0.05, transpose=4)
    assert not result.errors and collection_info(root)["request"]["expert"] == "expert"
    ds, table = open_dataset(root), episodes_table(root)
    song = load_song(SONGS[0], midi_dir=songs_dir)
    assert list(table["dart_noise"]) == [0.05, 0.05] and int(table["transpose"][0]) == 0
    shift = int(table["transpose"][1])
    assert shift in song.transpositions(4) and shift != 0

    class Spy:
        name = "spy"

        def __init__(self, actor):
            self.actor, self.chosen, self.told = actor, [], []

        def reset(self, env, seed):
            self.actor.reset(env, seed)

        def act(self, observation):
            action = self.actor.act(observation)
            self.chosen.append(np.array(action))
            return action

        def executed(self, action):
            self.told.append(np.array(action))
            self.actor.executed(action)

    env = worker_env()
    env.set_song(song.transposed(shift))
    spy = Spy(make_actor("expert"))
    episode = rollout(env, DartActor(spy, 0.05), int(table["seed"][1]), keep_observations=True)
    clean, executed = np.array(spy.chosen), episode.actions
    np.testing.assert_array_equal(episode.labels, clean)
    np.testing.assert_array_equal(np.array(spy.told), executed)  # the expert followed what was executed
    spec = env.action_spec()
    noise = (executed - clean)[:, :38] / (spec.maximum - spec.minimum)[:38]
    assert 0.03 < noise.std() < 0.06 and np.array_equal(executed[:, 38], clean[:, 38])  # sustain clean
    start = int(ds.meta.episodes[1]["dataset_from_index"])
    frames = [ds[start + t] for t in range(len(clean))]
    np.testing.assert_array_equal(np.stack([f["action"].numpy() for f in frames]), clean.astype(np.float32))
    np.testing.assert_array_equal(np.stack([f["executed_action"].numpy() for f in frames]),
                                  executed.astype(np.float32))
    assert float(table["f1"][1]) == pytest.approx(rollout_metrics(episode)["f1"])


def test_transposition_shifts_the_goals_and_refuses_to_leave_the_keys(songs_dir):
    from rp1m_bench.errors import SongError
    from rp1m_bench.music import load_song

    song = load_song(SONGS[0], midi_dir=songs_dir)
    lo, hi = song.key_range
    up = song.transposed(5)
    assert up.key_range == (lo + 5, hi + 5) and up.n_notes == song.n_notes and up.id == song.id
    np.testing.assert_array_equal(up.transposed(-5).notes, song.notes)
    assert song.transpositions(100) == list(range(-lo, 88 - hi))
    with pytest.raises(SongError, match="leaves the 88 keys"):
        song.transposed(88 - hi)


def test_frame_store_matches_lerobot_windows(dataset_root):
    horizons = Horizons(obs=2, pred=4)
    ds = open_dataset(dataset_root, delta_timestamps=horizons.delta_timestamps(20))
    store = FrameStore(ds, horizons)
    assert len(store) == ds.num_frames
    ends = [int(e["dataset_to_index"]) for e in ds.meta.episodes]
    for i in {0, 1, ends[0] - 2, ends[0] - 1, ends[0], ends[1] - 1, len(ds) - 1}:
        want, got = ds[i], store.batch([i])
        for key in ("observation.state", "observation.environment_state", "action"):
            torch.testing.assert_close(got[key][0], want[key].float(), rtol=0, atol=0)
            torch.testing.assert_close(got[f"{key}_is_pad"][0], want[f"{key}_is_pad"].bool())


def test_collect_again_reuses_and_extends(dataset_root, songs_dir):
    again = collect(SONGS[:2], rollouts=2, root=dataset_root, workers=1, midi_dir=songs_dir, progress=False)
    assert again.collected == [] and again.episodes == 4
    more = collect(SONGS[:3], rollouts=2, root=dataset_root, workers=1, midi_dir=songs_dir, progress=False)
    assert more.collected == [SONGS[2]] and sorted(more.reused) == sorted(SONGS[:2])
    assert again.merge_seconds == 0 and more.merge_seconds > 0  # a complete dataset is not merged again
    assert 0 < again.seconds < more.seconds  # the reuse reports the time it took, not 0
    assert open_dataset(dataset_root).num_episodes == 6


def test_shards_of_another_mujoco_release_are_not_reused(dataset_root, monkeypatch):
    """A dataset holds one physics: the shard names cover the MuJoCo release, the collection names it."""
    import mujoco

    from rp1m_bench.dataset import collection_info
    from rp1m_bench.dataset.collect import Request

    assert collection_info(dataset_root)["settings"]["mujoco"] == mujoco.__version__
    request = Request(SONGS[:2], 2, "expert:noise=0.01", 0)
    here = request.shard_name(SONGS[0])
    mark = dataset_root.with_name(dataset_root.name + ".shards") / here / "rp1m_shard.json"
    assert json.loads(mark.read_text())["mujoco"] == mujoco.__version__
    monkeypatch.setattr(mujoco, "__version__", "0.0.0")
    assert request.shard_name(SONGS[0]) != here


def test_collections_from_before_the_pin_read_as_native(dataset_root, tmp_path):
    """A request recorded before `numerics` existed is a native one: its shards keep their names, and
    its collection is complete for a native request (`--numerics native` extends it) and not a portable one."""
    import dataclasses
    import hashlib

    import mujoco

    from rp1m_bench.dataset.collect import Request, _is_complete

    old = {"songs": SONGS[:2], "rollouts": 2, "expert": "expert:noise=0.01", "seed": 0, "dart_noise": 0.0,
           "transpose": 0, "learner": None, "beta": 1.0, "dagger_round": -1}
    native = Request.from_json(old)
    assert native.numerics == "native"
    key = json.dumps([SONGS[0], 2, "expert:noise=0.01", 0, mujoco.__version__])  # the names before the pin
    assert native.shard_name(SONGS[0]) == f"midi_piece0_0-{hashlib.sha1(key.encode()).hexdigest()[:10]}"
    root = tmp_path / "rp1m"
    (root / "meta").mkdir(parents=True)
    (root / "meta" / "rp1m_collection.json").write_text(json.dumps({"request": old, "errors": {}}))
    assert _is_complete(root, native) and not _is_complete(root, dataclasses.replace(native, numerics="portable"))
    (root / "meta" / "rp1m_collection.json").write_text(json.dumps({"request": {**old, "later": 1}, "errors": {}}))
    assert not _is_complete(root, native)  # a request with fields this code does not know


def test_episodes_name_their_numerics_and_a_worker_without_the_pin_refuses(dataset_root, songs_dir, tmp_path,
                                                                          monkeypatch):
    """`rp1m/numerics` names the paths the expert computed with; under `--numerics portable` a worker
    computing with others (made to say so here) fails its song rather than mix two in one dataset."""
    from rp1m_bench import numerics
    from rp1m_bench.dataset.collect import collect_song

    assert set(episodes_table(dataset_root)["numerics"]) == {numerics.in_use()}
    assert collection_info(dataset_root)["request"]["numerics"] == "portable"
    monkeypatch.setattr(numerics, "pinnable", lambda: True)
    monkeypatch.setattr(numerics, "in_use", lambda: "openblas:SkylakeX numpy:AVX512")
    args = (SONGS[0], 1, "none", 0, str(tmp_path / "shard"), str(songs_dir))
    with pytest.raises(Rp1mError, match="not the AVX2 pin"):
        collect_song(*args, numerics_mode="portable")
    assert collect_song(*args, numerics_mode="native")["numerics"] == "openblas:SkylakeX numpy:AVX512"


@pytest.mark.skipif(not __import__("rp1m_bench.numerics").numerics.pinnable(), reason="x86-64 with AVX2 and FMA")
def test_collection_on_an_avx512_process_starts_its_worker_with_the_pin(songs_dir, tmp_path, monkeypatch):
    """A process computing with AVX-512 paths (made to say so) collects through a worker started with
    the pin, even with one worker, and its episodes record the worker's pinned paths."""
    from rp1m_bench import numerics

    here = numerics.in_use()
    monkeypatch.setattr(numerics, "in_use", lambda: "openblas:SkylakeX openblas:SkylakeX numpy:AVX512")
    result = collect(SONGS[:1], rollouts=1, expert="none", root=tmp_path / "rp1m", workers=1, midi_dir=songs_dir,
                     progress=False)
    assert not result.errors
    (label,) = set(episodes_table(tmp_path / "rp1m")["numerics"])
    assert numerics.pinned(label) and (label == here or not numerics.pinned(here))


def test_the_data_hash_is_of_the_values_not_the_files(dataset_root, tmp_path):
    """The same frames written again (another compression, row groups and split into files, as another
    pyarrow or merge would) keep `data_sha256` and change `content_sha256`; one changed value changes it."""
    import shutil

    import pyarrow as pa
    import pyarrow.parquet as pq

    from rp1m_bench.dataset import content_sha256

    copy = tmp_path / "copy" / "rp1m"
    shutil.copytree(dataset_root, copy)
    files = sorted((copy / "data").rglob("*.parquet"))
    for path in files:
        pq.write_table(pq.read_table(path), path, compression="zstd", row_group_size=7)
    assert data_sha256(copy) == data_sha256(dataset_root) is not None
    assert content_sha256(copy) != content_sha256(dataset_root)
    table = pq.read_table(files[0])
    half = table.num_rows // 2
    pq.write_table(table.slice(0, half), files[0])
    pq.write_table(table.slice(half), files[0].with_name(files[0].stem + "a.parquet"))  # sorts right after it
    assert data_sha256(copy) == data_sha256(dataset_root)
    files[0].with_name(files[0].stem + "a.parquet").unlink()
    reward = table.column("next.reward").to_numpy().copy()
    reward[3] += 1.0
    pq.write_table(table.set_column(table.schema.get_field_index("next.reward"), "next.reward",
                                    pa.array(reward, type=pa.float32())), files[0])
    assert data_sha256(copy) != data_sha256(dataset_root)
    assert data_sha256(tmp_path / "missing") is None


def test_the_hashes_are_computed_once_while_the_files_stay(dataset_root, tmp_path, monkeypatch):
    """`benchmark` and each cell's `train` ask for the same hashes: the files are read once, and again
    when a data file changes."""
    import shutil

    from rp1m_bench.dataset import load

    copy = tmp_path / "copy" / "rp1m"
    shutil.copytree(dataset_root, copy)
    calls, files = [], []
    real, real_files = load._data_sha256, load._content_sha256
    monkeypatch.setattr(load, "_data_sha256", lambda root: calls.append(root) or real(root))
    monkeypatch.setattr(load, "_content_sha256", lambda root: files.append(root) or real_files(root))
    first, first_files = data_sha256(copy), load.content_sha256(copy)
    assert data_sha256(copy) == first and load.content_sha256(copy) == first_files and len(calls) == len(files) == 1
    path = min((copy / "data").rglob("*.parquet"))
    path.write_bytes(path.read_bytes())  # the same bytes, a new mtime: read again
    assert data_sha256(copy) == first and len(calls) == 2
    extra = path.with_name(path.stem + "a.parquet")  # a file more (an appended round): read again
    extra.write_bytes(path.read_bytes())
    assert data_sha256(copy) != first and len(calls) == 3
    extra.unlink()
    assert load.content_sha256(tmp_path / "missing") is None


def test_bad_song_fails_alone(tmp_path, songs_dir):
    (songs_dir / "broken.mid").write_bytes(b"MThd not really")
    result = collect([SONGS[3], "midi:broken#0"], rollouts=1, expert="none", root=tmp_path / "rp1m",
                     workers=1, midi_dir=songs_dir, progress=False)
    assert list(result.errors) == ["midi:broken#0"] and "broken" in result.errors["midi:broken#0"]
    assert result.episodes == 1 and open_dataset(tmp_path / "rp1m").num_episodes == 1


def test_bad_requests_raise_one_clear_error(tmp_path, songs_dir):
    with pytest.raises(Rp1mError, match="rollouts"):
        collect(SONGS[:1], rollouts=0, root=tmp_path / "a")
    with pytest.raises(Rp1mError, match="unknown actor|expert"):
        collect(SONGS[:1], expert="nope", root=tmp_path / "a")
    foreign = tmp_path / "foreign"
    (foreign / "data").mkdir(parents=True)
    with pytest.raises(Rp1mError, match="not made by `rp1m-bench collect`"):
        collect(SONGS[:1], root=foreign, midi_dir=songs_dir)
    with pytest.raises(DatasetMissing, match="rp1m-bench collect"):
        open_dataset(tmp_path / "missing")


def _env(home: Path) -> dict:
    return {**os.environ, "HF_LEROBOT_HOME": str(home), "HF_HUB_OFFLINE": "1", "PYTHONWARNINGS": "ignore"}


def test_hub_leftover_then_collect_then_load_by_name(tmp_path, songs_dir):
    """LeRobotDataset("rp1m") with nothing local leaves an empty folder; collect copes; then it loads."""
    load = "from lerobot.datasets.lerobot_dataset import LeRobotDataset as L; d = L('rp1m'); print(d.num_episodes, d.num_frames)"
    failed = subprocess.run([sys.executable, "-c", load], env=_env(tmp_path), capture_output=True, text=True)
    assert failed.returncode != 0 and (tmp_path / "rp1m").is_dir()
    ours = subprocess.run(CLI + ["dataset", "info"], env=_env(tmp_path), capture_output=True, text=True)
    assert ours.returncode == 2 and "rp1m-bench collect" in ours.stderr and "Traceback" not in ours.stderr
    out = subprocess.run(CLI + ["collect", "--songs", SONGS[0], "--rollouts", "2", "--expert", "none",
                                "--midi-dir", str(songs_dir), "--json"],
                         env=_env(tmp_path), capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    loaded = subprocess.run([sys.executable, "-c", load], env=_env(tmp_path), capture_output=True, text=True)
    assert loaded.returncode == 0, loaded.stderr
    episodes, frames = map(int, loaded.stdout.split())
    assert episodes == 2 and frames == json.loads(out.stdout)["frames"]
    info = subprocess.run(CLI + ["dataset", "info"], env=_env(tmp_path), capture_output=True, text=True)
    assert info.returncode == 0, info.stderr
    info = json.loads(info.stdout)
    assert (info["episodes"], info["frames"], info["songs"]) == (2, frames, 1)
    assert info["collection"]["request"]["rollouts"] == 2
    assert info["numerics"] and info["data_sha256"] == data_sha256(tmp_path / "rp1m") is not None


def test_killed_collection_resumes_complete(tmp_path, songs_dir):
    """kill -9 while songs are in flight; the same command finishes with exactly what was asked."""
    root = tmp_path / "rp1m"
    argv = CLI + ["collect", "--songs", *SONGS, "--rollouts", "1", "--root", str(root), "--workers", "1",
                  "--midi-dir", str(songs_dir), "--json"]
    proc = subprocess.Popen(argv, env=_env(tmp_path), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    shards = root.with_name("rp1m.shards")
    deadline = time.time() + 240
    while time.time() < deadline and len(list(shards.glob("*/rp1m_shard.json"))) < 1:
        time.sleep(0.2)
    time.sleep(0.5)  # well inside the next song
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    finished = len(list(shards.glob("*/rp1m_shard.json")))
    assert 1 <= finished < len(SONGS)
    out = subprocess.run(argv, env=_env(tmp_path), capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert len(result["reused"]) >= finished and result["episodes"] == len(SONGS)
    assert not list(shards.glob(".tmp-*"))
    ds = open_dataset(root)
    table = episodes_table(root)
    assert ds.num_episodes == 4 and sorted(set(table["song_id"])) == sorted(SONGS)
    assert ds.num_frames == int(table["length"].sum()) == result["frames"]
    store = FrameStore(ds)  # every frame reads back
    assert len(store) == ds.num_frames and torch.isfinite(store.data["action"]).all()


def test_card_and_figures_come_from_the_data(dataset_root, tmp_path):
    from rp1m_bench.dataset.card import write_card
    from rp1m_bench.dataset.stats import dataset_statistics, plot_statistics

    table = episodes_table(dataset_root)
    card = write_card(dataset_root, out=tmp_path / "README.md")[-1].read_text()
    assert f"**{len(table)} episodes**" in card and SONGS[0] in card and "license: other" in card
    assert f"{table['f1'].mean():.3f}" in card and f"computed with `{table['numerics'][0]}`" in card
    stats = dataset_statistics(dataset_root)
    assert stats["episodes"] == len(table) and stats["total_presses"] > 0
    assert stats["white_key_share"] + stats["black_key_share"] == pytest.approx(1.0)
    assert set(stats["active_keys_per_piece"]) == set(table["piece"])
    assert all(0 < n <= 88 for n in stats["active_keys_per_piece"].values())
    paths = plot_statistics(stats, tmp_path / "figs")
    assert all(p.stat().st_size > 1000 for p in paths if p.suffix == ".png") and len(paths) == 4
    assert json.loads(paths[-1].read_text())["episodes"] == len(table)


def _authors_zarr(path: Path, dataset_root: Path, song: str, derive: bool) -> tuple[dict, list]:
    """Writes one task group in the RP1M authors' zarr layout from our collected episodes of `song`."""
    import zarr

    ds = open_dataset(dataset_root)
    table = episodes_table(dataset_root)
    rows = table[table["song_id"] == song]
    stacks = {k: [] for k in ("state", "env", "action")}
    for ep in rows["episode_index"]:
        e = ds.meta.episodes[int(ep)]
        idx = range(int(e["dataset_from_index"]), int(e["dataset_to_index"]))
        frames = [ds[i] for i in idx]
        stacks["state"].append(np.stack([f["observation.state"].numpy() for f in frames]))
        stacks["env"].append(np.stack([f["observation.environment_state"].numpy() for f in frames]))
        stacks["action"].append(np.stack([f["action"].numpy() for f in frames]))
    state, env, action = (np.stack(stacks[k]) for k in ("state", "env", "action"))
    root = zarr.open_group(str(path), mode="a")
    group = root.create_group(f"RoboPianist-test-{song.split(':')[1].split('#')[0]}_{0 if derive else 1}")
    arrays = {
        "actions": action, "hand_joints": state[..., :46], "hand_fingertips": state[..., 46:],
        "piano_states": env[..., :88] if derive else env[..., :89],
        "goals": env[..., 89:178] if derive else env[..., 89:],  # current step only, or with lookahead
    }
    for name, value in arrays.items():
        group.create_array(name, data=value)
    return {"state": state, "env": env, "action": action}, list(rows["f1"])


def test_convert_authors_zarr_layout(dataset_root, tmp_path):
    from rp1m_bench.dataset.convert import convert_zarr

    path = tmp_path / "rp1m.zarr"
    full, f1_full = _authors_zarr(path, dataset_root, SONGS[0], derive=False)
    derived, f1_derived = _authors_zarr(path, dataset_root, SONGS[1], derive=True)
    result = convert_zarr(path, tmp_path / "converted", progress=False)
    assert result["episodes"] == 4 and not result["errors"]
    ds = open_dataset(tmp_path / "converted")
    table = episodes_table(tmp_path / "converted")
    assert list(table["song_id"]) == ["RoboPianist-test-piece0_1"] * 2 + ["RoboPianist-test-piece1_0"] * 2
    store = FrameStore(ds)
    steps = full["state"].shape[1]
    for want, ep in ((full, 0), (derived, 2)):
        e = ds.meta.episodes[ep]
        rows = np.arange(int(e["dataset_from_index"]), int(e["dataset_to_index"]))
        got = store.batch(rows)
        np.testing.assert_array_equal(got["observation.state"][:, 0].numpy(), want["state"][0])
        np.testing.assert_array_equal(got["observation.environment_state"][:, 0].numpy(), want["env"][0])
        np.testing.assert_array_equal(got["action"][:, 0].numpy(), want["action"][0])
    # F1 recomputed from key positions on T-1 steps agrees with the collected F1 on T steps
    assert np.allclose(table["f1"][:2], f1_full, atol=2 / steps)
    assert np.allclose(table["f1"][2:], f1_derived, atol=2 / steps)
    with pytest.raises(Rp1mError, match="not a zarr group|no task groups"):
        convert_zarr(tmp_path / "nothing", tmp_path / "x", progress=False)


@pytest.mark.slow
def test_collection_fans_out_over_ray(tmp_path, songs_dir):
    pytest.importorskip("ray")
    result = collect(SONGS[:2], rollouts=1, expert="none", root=tmp_path / "rp1m", midi_dir=songs_dir,
                     ray_address="local", progress=False)
    assert not result.errors and result.episodes == 2
    assert open_dataset(tmp_path / "rp1m").num_episodes == 2
