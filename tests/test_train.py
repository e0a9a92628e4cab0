"""`rp1m-bench train`: checkpoints, resume, determinism, evaluation and every bad input's error.

A small world: a splits file whose pool is three short MIDI melodies (subsets 2 and 3), and a
dataset collected from them, so that a training run takes seconds.
"""

import json
from pathlib import Path

import pytest
from conftest import make_world
from safetensors.torch import load_file

from rp1m_bench.cli import main
from rp1m_bench.evaluation import evaluate, evaluate_song, mean_metrics
from rp1m_bench.train import TrainSettings, train

SMALL = {"hidden_dims": [32]}


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    yield make_world(tmp_path_factory.mktemp("world"), mp)
    mp.undo()


def settings(world, out, **kw):
    base = dict(policy="bc-mlp", songs=2, steps=30, out=out, root=world["root"], overrides=SMALL,
                batch_size=64, eval_songs=0, save_every=10, log_every=10, wandb_mode="disabled",
                device="cpu", progress=False)
    return TrainSettings(**{**base, **kw})


def weights(out: Path) -> dict:
    return load_file(str(out / "checkpoint" / "model.safetensors"))


def test_train_writes_a_safetensors_checkpoint_and_evaluates(world, tmp_path):
    result = train(settings(world, tmp_path / "run", eval_songs=2, eval_workers=1))
    ckpt = tmp_path / "run" / "checkpoint"
    assert {p.name for p in ckpt.iterdir()} == {
        "model.safetensors", "policy.json", "training_state.safetensors", "training_state.json"}
    meta = json.loads((ckpt / "policy.json").read_text())
    assert meta["policy"] == "bc-mlp" and meta["training_songs"] == ["midi:m0#0", "midi:m1#0"]
    assert meta["dataset"].startswith("rp1m@") and meta["episodes"] == 2 and meta["step"] == 30
    assert len(meta["obs_normalizer"]["min"]) == 1144 and len(meta["action_normalizer"]["max"]) == 39
    final = result.history[-1]
    assert final["eval_songs"] == 2 and not final["eval_errors"]
    again = evaluate(f"policy:{ckpt}", ["midi:m0#0", "midi:m1#0"], seed=0, workers=1, progress=False)
    assert final["eval_f1"] == mean_metrics(again)["f1"]  # the evaluation the history reports is the evaluator's
    losses = [h["loss"] for h in result.history if "loss" in h]
    assert losses[-1] < losses[0]
    assert not [p for p in tmp_path.rglob("*") if p.suffix in (".pt", ".pth", ".pkl", ".ckpt")]


def test_same_seed_same_result_and_resume_continues_exactly(world, tmp_path, monkeypatch):
    a = train(settings(world, tmp_path / "a"))
    b = train(settings(world, tmp_path / "b"))
    wa, wb = weights(a.out), weights(b.out)
    assert all((wa[k] == wb[k]).all() for k in wa)

    import policies.bc_mlp as bc

    real, calls = bc.BCMLP.compute_loss, {"n": 0}

    def dies_at_step_25(self, obs, actions):
        calls["n"] += 1
        if calls["n"] == 25:
            raise KeyboardInterrupt  # as if the run were killed after the checkpoint at step 20
        return real(self, obs, actions)

    monkeypatch.setattr(bc.BCMLP, "compute_loss", dies_at_step_25)
    with pytest.raises(KeyboardInterrupt):
        train(settings(world, tmp_path / "c"))
    monkeypatch.setattr(bc.BCMLP, "compute_loss", real)
    assert json.loads((tmp_path / "c" / "checkpoint" / "training_state.json").read_text())["step"] == 20
    saved = tmp_path / "c" / "checkpoint" / "policy.json"  # as saved before BC-MLP had goal_window: still resumes
    meta = json.loads(saved.read_text())
    del meta["config"]["goal_window"]
    saved.write_text(json.dumps(meta))
    c = train(settings(world, tmp_path / "c"))
    assert c.resumed_from == 20 and c.step == 30
    wc = weights(c.out)
    assert all((wa[k] == wc[k]).all() for k in wa)


@pytest.mark.parametrize("name", ["bet", "dp-u", "dp-t"])
def test_every_policy_trains_saves_and_acts(world, tmp_path, name):
    small = {"bet": {"n_layer": 1, "n_head": 2, "n_embd": 16, "n_bins": 4, "kmeans_iters": 5},
             "dp-u": {"down_dims": [16, 32, 64], "diffusion_step_embed_dim": 16, "kernel_size": 3,
                      "inference": "ddim", "inference_steps": 3},
             "dp-t": {"n_layer": 1, "n_head": 2, "n_emb": 16, "inference": "ddim", "inference_steps": 3}}[name]
    result = train(settings(world, tmp_path / name, policy=name, overrides=small, steps=12, eval_songs=1,
                            eval_workers=1))
    again = evaluate(f"policy:{result.out}", ["midi:m0#0"], seed=0, workers=1, progress=False)
    assert result.step == 12 and result.history[-1]["eval_f1"] == mean_metrics(again)["f1"]
    if name != "bet":  # the diffusion policies act with EMA weights, which differ from the raw ones
        raw = load_file(str(result.out / "checkpoint" / "training_state.safetensors"))
        acting = weights(result.out)
        assert any(not (acting[k] == raw[f"model.{k}"]).all() for k in acting if k.startswith("net."))


def test_two_processes_train_the_model_one_process_trains(world, tmp_path):
    # data parallel through accelerate (here 2 CPU processes over gloo, as on several GPUs):
    # each process takes half of the same global batch and gradients are averaged
    import os
    import socket
    import subprocess
    import sys

    one = train(settings(world, tmp_path / "one", steps=12, precision="fp32"))
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node", "2", "--master_port", str(port),
           "-m", "rp1m_bench.cli", "train", "--policy", "bc-mlp", "--songs", "2", "--steps", "12",
           "--out", str(tmp_path / "two"), "--root", str(world["root"]), "--batch-size", "64",
           "--set", "hidden_dims=[32]", "--eval-songs", "0", "--wandb-mode", "disabled", "--device", "cpu",
           "--precision", "fp32", "--json"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.count('"step": 12') == 1  # one report, from the first process
    a, b = weights(one.out), weights(tmp_path / "two")
    assert a.keys() == b.keys()
    for k in a:
        assert (a[k] - b[k]).abs().max() < 1e-4, k
    moved = load_file(str(tmp_path / "two" / "checkpoint" / "model.safetensors"))
    assert any((moved[k] != 0).any() for k in moved)


def test_bad_inputs_fail_with_one_clear_error(world, tmp_path, capsys):
    def run(*argv):
        code = main(["train", "--root", str(world["root"]), "--wandb-mode", "disabled", "--json", *argv])
        return code, capsys.readouterr().err

    out = tmp_path / "never"
    code, err = run("--policy", "dp-x", "--out", str(out))
    assert code == 2 and "unknown policy 'dp-x'" in err and not out.exists()
    code, err = run("--policy", "bc-mlp", "--songs", "7", "--out", str(out))
    assert code == 2 and "nested subset sizes [2, 3]" in err and not out.exists()
    code, err = run("--policy", "bc-mlp", "--songs", "3", "--min-f1", "1.01", "--out", str(out))
    assert code == 2 and "F1 ≥ 1.01" in err and not out.exists()
    code, err = run("--policy", "bc-mlp", "--set", "hidden_dim=[3]", "--out", str(out))
    assert code == 2 and "unknown bc-mlp config keys ['hidden_dim']" in err and not out.exists()
    code = main(["train", "--policy", "bc-mlp", "--songs", "2", "--root", str(tmp_path / "nothing"), "--out", str(out)])
    assert code == 2 and "rp1m-bench collect" in capsys.readouterr().err and not out.exists()
    # a run folder of another policy is refused, not overwritten
    train(settings(world, tmp_path / "bc", steps=5))
    code, err = run("--policy", "dp-t", "--out", str(tmp_path / "bc"), "--songs", "2")
    assert code == 2 and "holds a 'bc-mlp' run, not 'dp-t'" in err
    code = main(["eval", "--actor", f"policy:{tmp_path / 'nothing'}", "--songs", "midi:m0#0", "--no-floors"])
    assert code != 0 and "not an rp1m policy checkpoint" in capsys.readouterr().err


def test_dataset_without_rp1m_features_is_refused(world, tmp_path):
    from rp1m_bench.dataset.writer import _writer_class
    from rp1m_bench.errors import Rp1mError

    other = _writer_class().create(repo_id="rp1m", fps=20, root=tmp_path / "other", use_videos=False,
                                   features={"action": {"dtype": "float32", "shape": (2,), "names": None}})
    other.finalize()
    with pytest.raises(Rp1mError, match="no feature 'observation.state'"):
        from rp1m_bench.dataset import open_dataset

        open_dataset(tmp_path / "other")


def test_eval_cli_scores_a_checkpoint(world, tmp_path, capsys):
    train(settings(world, tmp_path / "run", steps=5))
    code = main(["eval", "--actor", f"policy:{tmp_path / 'run'}", "--songs", "midi:m0#0", "--no-floors",
                 "--workers", "1", "--json"])
    report = json.loads(capsys.readouterr().out)
    assert code == 0 and report["songs"][0]["f1"] == evaluate_song(f"policy:{tmp_path / 'run'}", "midi:m0#0").metrics["f1"]


def test_a_kill_between_the_two_renames_of_a_save_resumes_from_the_last_checkpoint(world, tmp_path, monkeypatch):
    """Saving swaps the checkpoint folder in with two renames; killed between them, only
    checkpoint.old is left, and the next run puts it back and resumes instead of starting over."""
    import rp1m_bench.checkpoint as checkpoint
    from rp1m_bench.atomic import swap_in

    whole = train(settings(world, tmp_path / "whole"))
    saves = []

    class Killed(BaseException):
        pass

    def kill() -> None:
        raise Killed

    def swap_then_die(built, folder):
        saves.append(folder)
        swap_in(built, folder, between=kill if len(saves) == 2 else None)

    monkeypatch.setattr(checkpoint, "swap_in", swap_then_die)
    with pytest.raises(Killed):
        train(settings(world, tmp_path / "run"))
    ckpt = tmp_path / "run" / "checkpoint"
    assert not ckpt.exists() and (tmp_path / "run" / "checkpoint.old" / "policy.json").exists()
    monkeypatch.undo()
    resumed = train(settings(world, tmp_path / "run"))
    assert resumed.resumed_from == 10 and not (tmp_path / "run" / "checkpoint.old").exists()
    w, v = weights(whole.out), weights(resumed.out)
    assert all((w[k] == v[k]).all() for k in w)
