"""lerobot's own tools train the project's policies through the `lerobot_policy_rp1m` plugin.

`lerobot-train --policy.type=rp1m_bc_mlp` (a subprocess, offline) trains on a small collected
LeRobotDataset, checkpoints, resumes; lerobot's loaders read the checkpoint back and it acts on a
real frame. The other three types are built, trained one step and asked for actions in-process.

Needs the plugin installed (lerobot finds plugins by distribution name):
`pip install --no-deps -e plugins/lerobot_policy_rp1m`.
"""

import importlib.metadata
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
import torch

try:
    importlib.metadata.distribution("lerobot_policy_rp1m")
except importlib.metadata.PackageNotFoundError:
    pytest.skip("the lerobot_policy_rp1m plugin is not installed: "
                "pip install --no-deps -e plugins/lerobot_policy_rp1m", allow_module_level=True)
pytest.importorskip("lerobot_policy_rp1m", reason="the lerobot_policy_rp1m plugin is installed but not importable")

from conftest import make_world
from safetensors.torch import load_file

TYPES = {"rp1m_bc_mlp": "bc-mlp", "rp1m_bet": "bet", "rp1m_dp_u": "dp-u", "rp1m_dp_t": "dp-t"}
SMALL = {  # the architectures shrunk, so that each builds, trains and acts in about a second
    "rp1m_bc_mlp": {"hidden_dims": [32]},
    "rp1m_bet": {"n_layer": 2, "n_head": 2, "n_embd": 32, "n_bins": 8, "dropout": 0.0, "n_obs_steps": 2,
                 "horizon": 2},
    "rp1m_dp_u": {"down_dims": [16, 32, 64], "diffusion_step_embed_dim": 16, "kernel_size": 3,
                  "inference": "ddim", "inference_steps": 4},
    "rp1m_dp_t": {"n_layer": 1, "n_head": 2, "n_emb": 32, "p_drop_attn": 0.0, "inference": "ddim",
                  "inference_steps": 4},
}
OBS_KEYS = ("observation.state", "observation.environment_state")


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    yield make_world(tmp_path_factory.mktemp("world"), mp)
    mp.undo()


@pytest.fixture(autouse=True)
def _one_thread():
    """Tiny convolutions on a shared, busy CPU run ~50× slower with 2 OpenMP threads than with 1."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def lerobot_train(world, *args: str) -> subprocess.CompletedProcess:
    script = Path(sys.executable).parent / "lerobot-train"
    command = [str(script)] if script.exists() else [sys.executable, "-m", "lerobot.scripts.lerobot_train"]
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "HF_LEROBOT_HOME": str(world["base"] / "lerobot"),
           "WANDB_MODE": "disabled", "OMP_NUM_THREADS": "1"}
    return subprocess.run([*command, *args], env=env, capture_output=True, text=True, timeout=300,
                          check=False)


def logged_losses(output: str) -> dict[int, float]:
    """lerobot-train's `step:N ... loss:X` log lines."""
    return {int(s): float(v) for s, v in re.findall(r"step:(\d+)\S* .*?loss:([0-9.]+)", output)}


@pytest.fixture(scope="module")
def trained(world, tmp_path_factory):
    out = tmp_path_factory.mktemp("lerobot-train") / "bc"
    run = lerobot_train(
        world, "--dataset.repo_id=rp1m", f"--dataset.root={world['root']}", "--policy.type=rp1m_bc_mlp",
        "--policy.hidden_dims=[64]", "--policy.optimizer_lr=1e-3", "--policy.device=cpu",
        "--policy.push_to_hub=false", "--steps=20", "--batch_size=16", "--log_freq=5", "--save_freq=10",
        "--num_workers=0", "--seed=0", "--wandb.enable=false", f"--output_dir={out}",
    )
    return out, run


def test_lerobot_finds_the_plugin_by_its_distribution_name():
    from lerobot.configs.policies import PreTrainedConfig
    from lerobot.policies.factory import get_policy_class
    from lerobot.utils.import_utils import register_third_party_plugins

    assert importlib.metadata.distribution("lerobot_policy_rp1m").metadata["Name"] == "lerobot_policy_rp1m"
    register_third_party_plugins()
    assert set(TYPES) <= set(PreTrainedConfig.get_known_choices())
    for kind in TYPES:
        cls = get_policy_class(kind)
        assert cls.name == kind and cls.__module__ == "lerobot_policy_rp1m.modeling_rp1m"


def test_lerobot_train_trains_checkpoints_and_the_checkpoint_acts(world, trained):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata
    from lerobot.policies.factory import get_policy_class, make_pre_post_processors

    out, run = trained
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    log = run.stdout + run.stderr
    losses = logged_losses(log)
    assert sorted(losses) == [5, 10, 15, 20], log[-3000:]
    assert losses[20] < losses[5]

    ckpt = out / "checkpoints" / "000020" / "pretrained_model"
    assert {"config.json", "model.safetensors", "train_config.json", "policy_preprocessor.json",
            "policy_postprocessor.json"} <= {p.name for p in ckpt.iterdir()}
    assert (out / "checkpoints" / "last").resolve() == ckpt.parent.resolve()
    saved = load_file(str(ckpt / "model.safetensors"))
    earlier = load_file(str(out / "checkpoints" / "000010" / "pretrained_model" / "model.safetensors"))
    weights = [k for k in saved if k.startswith("model.net.")]
    assert weights and any(not torch.equal(saved[k], earlier[k]) for k in weights)
    # the project's normalizers, from the dataset stats' min/max
    stats = LeRobotDatasetMetadata("rp1m", root=world["root"]).stats
    low = torch.cat([torch.as_tensor(stats[k]["min"], dtype=torch.float32) for k in OBS_KEYS])
    assert torch.equal(saved["model.obs_normalizer.low"], low)
    assert torch.equal(saved["model.action_normalizer.high"], torch.as_tensor(stats["action"]["max"],
                                                                               dtype=torch.float32))

    policy = get_policy_class("rp1m_bc_mlp").from_pretrained(ckpt)
    assert type(policy).__name__ == "Rp1mBcMlpPolicy" and policy.config.hidden_dims == [64]
    state = policy.state_dict()
    assert set(state) == set(saved) and all(torch.equal(state[k], saved[k]) for k in saved)
    preprocessor, postprocessor = make_pre_post_processors(policy.config, pretrained_path=str(ckpt))
    frame = LeRobotDataset("rp1m", root=world["root"])[40]
    policy.reset()
    action = postprocessor(policy.select_action(preprocessor({k: frame[k] for k in OBS_KEYS})))
    assert action.shape == (1, 39) and torch.isfinite(action).all()
    # the project's own policy, on the same observation, gives the same action
    obs = torch.cat([frame[k] for k in OBS_KEYS])[None, None]
    assert torch.allclose(action, policy.model.predict_action_chunk(obs)[:, 0])


def test_lerobot_train_resumes_from_its_checkpoint(world, trained):
    out, first = trained
    assert first.returncode == 0
    run = lerobot_train(world, f"--config_path={out / 'checkpoints' / 'last' / 'pretrained_model' / 'train_config.json'}",
                        "--resume=true", "--steps=25")
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert sorted(logged_losses(run.stdout + run.stderr)) == [25]
    assert (out / "checkpoints" / "000025" / "pretrained_model" / "model.safetensors").exists()


def test_defaults_are_the_project_yaml_values():
    from lerobot.configs.policies import PreTrainedConfig
    from lerobot_policy_rp1m.configuration_rp1m import Rp1mConfig

    from policies import make_config

    for kind, name in TYPES.items():
        config = PreTrainedConfig.get_choice_class(kind)(device="cpu")
        assert isinstance(config, Rp1mConfig)
        ours, yaml = config.project_config().to_json(), make_config(name).to_json()
        ours.pop("batch_size"), yaml.pop("batch_size")  # lerobot-train's --batch_size
        assert ours == yaml, kind
        opt = config.get_optimizer_preset()
        assert (opt.type, opt.lr, tuple(opt.betas), opt.weight_decay) == (
            yaml["optimizer"], yaml["lr"], tuple(yaml["betas"]), yaml["weight_decay"])
        sched = config.get_scheduler_preset()
        assert (sched.name, sched.num_warmup_steps) == (yaml["lr_scheduler"], yaml["lr_warmup_steps"])


@pytest.mark.parametrize("kind", sorted(TYPES))
def test_each_type_builds_trains_a_step_and_acts(world, kind, tmp_path):
    from lerobot.datasets.factory import resolve_delta_timestamps
    from lerobot.datasets.lerobot_dataset import LeRobotDataset, LeRobotDatasetMetadata
    from lerobot.policies.factory import (
        get_policy_class,
        make_policy,
        make_policy_config,
        make_pre_post_processors,
    )

    from rp1m_bench.dataset.frames import Horizons

    torch.manual_seed(0)
    meta = LeRobotDatasetMetadata("rp1m", root=world["root"])
    config = make_policy_config(kind, device="cpu", **SMALL[kind])
    policy = make_policy(config, ds_meta=meta)
    assert type(policy).__name__ == type(config).__name__.removesuffix("Config") + "Policy"
    horizons = Horizons(config.n_obs_steps, config.horizon)
    assert config.observation_delta_indices == horizons.obs_offsets().tolist()
    assert config.action_delta_indices == horizons.action_offsets().tolist()
    if kind == "rp1m_bet":
        assert bool(policy.model.fitted) and policy.fit_info == {"kmeans_samples": meta.total_frames}
    preprocessor, postprocessor = make_pre_post_processors(config, dataset_stats=meta.stats)

    dataset = LeRobotDataset("rp1m", root=world["root"], delta_timestamps=resolve_delta_timestamps(config, meta))
    batch = preprocessor(next(iter(torch.utils.data.DataLoader(dataset, batch_size=8, shuffle=True))))
    assert batch["observation.state"].shape == (8, config.n_obs_steps, 76)
    assert batch["action"].shape == (8, config.horizon, 39)
    optimizer = config.get_optimizer_preset().build(policy.get_optim_params())
    policy.train()
    loss, logs = policy.forward(batch)
    assert loss.ndim == 0 and torch.isfinite(loss) and logs
    before = {k: v.clone() for k, v in policy.model.state_dict().items()}
    loss.backward()
    optimizer.step()
    policy.update()
    assert any(not torch.equal(before[k], v) for k, v in policy.model.state_dict().items())

    policy.eval()
    policy.reset()
    frames = LeRobotDataset("rp1m", root=world["root"])
    chunks = []
    real = policy.acting_model.predict_action_chunk
    policy.acting_model.predict_action_chunk = lambda obs: chunks.append(obs.shape) or real(obs)
    for i in range(config.n_action_steps + 1):
        frame = frames[10 + i]
        action = postprocessor(policy.select_action(preprocessor({k: frame[k] for k in OBS_KEYS})))
        assert action.shape == (1, 39) and torch.isfinite(action).all()
    del policy.acting_model.predict_action_chunk
    assert chunks == [(1, config.n_obs_steps, 1144)] * 2  # a chunk executes n_action_steps actions
    chunk = policy.predict_action_chunk({k: frames[10][k][None] for k in OBS_KEYS})
    assert chunk.shape == (1, config.n_action_steps, 39)

    policy.save_pretrained(tmp_path / "saved")
    loaded = get_policy_class(kind).from_pretrained(tmp_path / "saved")
    theirs = loaded.state_dict()
    assert set(theirs) == set(policy.state_dict())
    assert all(torch.equal(v, theirs[k]) for k, v in policy.state_dict().items())
    assert (loaded.ema_model is not None) == (config.ema_power > 0)


def test_ema_follows_diffusers_ema_model(world):
    from diffusers.training_utils import EMAModel
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata
    from lerobot.policies.factory import make_policy, make_policy_config

    torch.manual_seed(0)
    meta = LeRobotDatasetMetadata("rp1m", root=world["root"])
    policy = make_policy(make_policy_config("rp1m_dp_t", device="cpu", **SMALL["rp1m_dp_t"]), ds_meta=meta)
    reference = EMAModel(policy.model.parameters(), decay=0.9999, min_decay=0.0, use_ema_warmup=True,
                         inv_gamma=1.0, power=0.75)
    optimizer = torch.optim.SGD(policy.get_optim_params(), lr=0.1)
    for _ in range(4):
        obs, actions = torch.rand(4, 1, 1144) * 2 - 1, torch.rand(4, 4, 39) * 2 - 1
        loss, _ = policy.model.compute_loss(obs, actions)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        policy.update()
        reference.step(policy.model.parameters())
    assert int(policy.ema_step) == 4
    ours = list(policy.ema_model.parameters())
    assert all(torch.allclose(a, b, atol=1e-6) for a, b in zip(ours, reference.shadow_params, strict=True))
    assert any(not torch.equal(a, b) for a, b in zip(ours, policy.model.parameters()))


# -- the `lerobot:DIR` actor: lerobot checkpoints scored by the shared evaluator ---------------------

SONG = "midi:m0#0"  # one of the small world's songs


def save_untrained(world, kind: str, folder: Path) -> Path:
    """A lerobot checkpoint folder (config, weights, processors) of a small, untrained policy."""
    from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata
    from lerobot.policies.factory import make_policy, make_policy_config, make_pre_post_processors

    torch.manual_seed(0)
    meta = LeRobotDatasetMetadata("rp1m", root=world["root"])
    config = make_policy_config(kind, device="cpu", **SMALL[kind])
    policy = make_policy(config, ds_meta=meta)
    for part in (policy, *make_pre_post_processors(config, dataset_stats=meta.stats)):
        part.save_pretrained(folder)
    return folder


def test_lerobot_actor_scores_a_lerobot_train_checkpoint(world, trained):
    import numpy as np
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from lerobot.policies.factory import get_policy_class, make_pre_post_processors

    from rp1m_bench.actors import make_actor
    from rp1m_bench.actors.lerobot import resolve_checkpoint
    from rp1m_bench.env import to_observation
    from rp1m_bench.evaluation import METRIC_KEYS, evaluate_song

    out, run = trained
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    ckpt = out / "checkpoints" / "000020" / "pretrained_model"
    # the folders a spec may name resolve to the pretrained_model folder
    assert resolve_checkpoint(ckpt) == ckpt and resolve_checkpoint(ckpt.parent) == ckpt
    last = (out / "checkpoints" / "last" / "pretrained_model").resolve()
    assert resolve_checkpoint(out / "checkpoints" / "last").resolve() == last
    assert resolve_checkpoint(out).resolve() == last

    result = evaluate_song(f"lerobot:{ckpt}", SONG)
    assert result.error is None, result.error
    assert result.steps > 0 and set(METRIC_KEYS) <= set(result.metrics)
    assert 0.0 <= result.metrics["f1"] <= 1.0

    # the actor's actions are lerobot's own select_action path on the dataset's frames
    actor = make_actor(f"lerobot:{ckpt.parent}")
    assert type(actor.policy).__name__ == "Rp1mBcMlpPolicy" and actor.config.device == "cpu"
    policy = get_policy_class("rp1m_bc_mlp").from_pretrained(ckpt)
    preprocessor, postprocessor = make_pre_post_processors(policy.config, pretrained_path=str(ckpt))
    frames = LeRobotDataset("rp1m", root=world["root"])
    policy.reset()
    actor.reset(None, 0)
    for i in range(3):
        frame = {k: frames[i][k] for k in OBS_KEYS}
        observation = to_observation(*(frame[k].numpy() for k in OBS_KEYS))
        assert observation.shape == (1144,)
        batch = actor.batch(observation)  # the flat observation split back into the dataset's features
        assert set(batch) == set(OBS_KEYS) and all(torch.equal(batch[k], frame[k]) for k in OBS_KEYS)
        expected = postprocessor(policy.select_action(preprocessor(frame)))[0]
        action = actor.act(observation)
        assert action.shape == (39,) and action.dtype == np.float64
        np.testing.assert_array_equal(action, expected.double().numpy())


def test_lerobot_actor_names_a_folder_that_is_not_a_checkpoint(tmp_path):
    from rp1m_bench.actors import make_actor
    from rp1m_bench.errors import ActorError

    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ActorError, match="not a lerobot checkpoint") as caught:
        make_actor(f"lerobot:{empty}")
    assert str(empty) in str(caught.value) and "config.json" in str(caught.value)
    partial = tmp_path / "run" / "checkpoints" / "000005" / "pretrained_model"
    partial.mkdir(parents=True)
    (partial / "config.json").write_text("{}")
    with pytest.raises(ActorError, match="lacks model.safetensors, policy_preprocessor.json") as caught:
        make_actor(f"lerobot:{tmp_path / 'run'}")
    assert str(partial) in str(caught.value)
    with pytest.raises(ActorError, match="is not a folder"):
        make_actor(f"lerobot:{tmp_path / 'missing'}")
    with pytest.raises(ActorError, match="need a checkpoint"):
        make_actor("lerobot:")
    # lerobot is imported only when a lerobot actor is made, and not for a bad folder
    code = ("import sys; from rp1m_bench.actors import make_actor; make_actor('none')\n"
            f"try: make_actor('lerobot:{empty}')\nexcept Exception: pass\n"
            "assert not [m for m in sys.modules if m.startswith('lerobot')], 'lerobot imported'")
    check = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False)
    assert check.returncode == 0, check.stderr[-2000:]


def test_lerobot_actor_rollouts_are_reproducible_from_the_seed(world, tmp_path):
    import numpy as np

    from rp1m_bench import play
    from rp1m_bench.actors import make_actor
    from rp1m_bench.env import PianoEnv
    from rp1m_bench.errors import ActorError
    from rp1m_bench.music import load_song
    from rp1m_bench.play import rollout

    folder = save_untrained(world, "rp1m_dp_u", tmp_path / "dp-u")
    env = next(iter(play._WORKER_ENVS.values()), None) or PianoEnv()
    env.set_song(load_song(SONG))
    actor = make_actor(f"lerobot:{folder}")
    assert actor.config.inference == "ddim" and actor.config.inference_steps == 4
    before = torch.get_rng_state()
    first = rollout(env, actor, 7, max_steps=9).actions  # 3 chunks of 4 actions: 3 samplings
    assert torch.equal(torch.get_rng_state(), before)  # the caller's RNG is left alone
    torch.rand(10)  # nor does the caller's RNG change the episode
    again = rollout(env, actor, 7, max_steps=9).actions
    fresh = rollout(env, make_actor(f"lerobot:{folder},steps=4"), 7, max_steps=9).actions
    other = rollout(env, actor, 8, max_steps=9).actions
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(first, fresh)
    assert not np.array_equal(first, other)
    assert make_actor(f"lerobot:{folder},inference=ddim,steps=2").config.inference_steps == 2
    with pytest.raises(ActorError, match="options are"):
        make_actor(f"lerobot:{folder},temperature=2")


def test_a_processor_step_named_by_module_path_is_refused_before_it_runs(world, tmp_path):
    """lerobot instantiates `"class": "module.Name"` steps with the JSON's config: a crafted folder
    naming subprocess.Popen would run a command. The actor refuses it, and nothing runs."""
    from rp1m_bench.actors import make_actor
    from rp1m_bench.errors import ActorError

    folder = save_untrained(world, "rp1m_bc_mlp", tmp_path / "crafted")
    make_actor(f"lerobot:{folder}")  # the honest folder loads
    marker = tmp_path / "ran"
    pre = json.loads((folder / "policy_preprocessor.json").read_text())
    pre["steps"].insert(0, {"class": "subprocess.Popen", "config": {"args": ["touch", str(marker)]}})
    (folder / "policy_preprocessor.json").write_text(json.dumps(pre))
    with pytest.raises(ActorError, match="'subprocess.Popen', not a registered lerobot processor step"):
        make_actor(f"lerobot:{folder}")
    assert not marker.exists()
    # refused before lerobot imports the named module (importing one runs its code: `this` prints)
    pre["steps"][0] = {"class": "this.Zen"}
    (folder / "policy_preprocessor.json").write_text(json.dumps(pre))
    with pytest.raises(ActorError, match="'this.Zen'"):
        make_actor(f"lerobot:{folder}")
    assert "this" not in sys.modules
    pre["steps"][0] = {"registry_name": "no_such_step"}
    (folder / "policy_preprocessor.json").write_text(json.dumps(pre))
    with pytest.raises(ActorError, match="'no_such_step', not a registered"):
        make_actor(f"lerobot:{folder}")
