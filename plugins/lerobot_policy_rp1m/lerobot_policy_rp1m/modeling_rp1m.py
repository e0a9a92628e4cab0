"""lerobot policies wrapping the project's `policies` (BC-MLP, BeT, DP-U, DP-T), not reimplementing them.

`Rp1m<Name>Policy.model` is the project's `policies.base.Policy` (built by `policies.make_policy`,
so training computes exactly the project's `compute_loss`); the wrapper adds what lerobot expects:

- `forward(batch)`: the project's `training_batch` (concatenates observation.state and
  observation.environment_state, normalizes) and `compute_loss` → (loss, logs).
- normalization inside the policy: the project's min–max normalizers, built from the dataset
  stats' min/max when the policy is built for training and saved with the weights (lerobot's
  processors only rename, batch and move data; see configuration_rp1m).
- `update()`: lerobot-train calls it after each optimizer step; with `ema_power > 0` it steps the
  project's EMA (`policies.base.make_ema`: diffusers' EMAModel, as the project's trainer) whose
  shadow weights are the parameters of a copy of the model (`ema_model`), so that they are saved
  with the weights, and act.
- `select_action(batch)`: keeps the last `n_obs_steps` observations (the first one repeated at an
  episode's start) and a queue of the `n_action_steps` actions of the last predicted chunk.
- BeT's k-means bins: fitted on the dataset's normalized actions when the policy is built from a
  dataset for fresh training (lerobot's `make_policy` passes `dataset_meta`).
"""

from __future__ import annotations

import copy
import logging
from collections import deque
from pathlib import Path

import torch
from lerobot.policies.pretrained import PreTrainedPolicy
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE
from torch import Tensor

from lerobot_policy_rp1m.configuration_rp1m import (
    Rp1mBcMlpConfig,
    Rp1mBetConfig,
    Rp1mConfig,
    Rp1mDpTConfig,
    Rp1mDpUConfig,
)
from policies.base import make_ema

logger = logging.getLogger(__name__)


def _stat(stats: dict, key: str, name: str) -> Tensor:
    try:
        value = stats[key][name]
    except KeyError:
        raise ValueError(f"the dataset stats have no {name!r} for {key!r}: rp1m policies normalize by min/max") from None
    return torch.as_tensor(value, dtype=torch.float32).flatten()


def _normalizers(config: Rp1mConfig, stats: dict | None):
    """The project's normalizers: from the stats' min/max, or placeholders that loaded weights replace."""
    from policies.normalizer import Normalizer

    if stats is not None:
        obs_low = torch.cat([_stat(stats, OBS_STATE, "min"), _stat(stats, OBS_ENV_STATE, "min")])
        obs_high = torch.cat([_stat(stats, OBS_STATE, "max"), _stat(stats, OBS_ENV_STATE, "max")])
        return Normalizer(obs_low, obs_high), Normalizer(_stat(stats, ACTION, "min"), _stat(stats, ACTION, "max"))
    obs_dim = config.input_features[OBS_STATE].shape[0] + config.input_features[OBS_ENV_STATE].shape[0]
    act_dim = config.output_features[ACTION].shape[0]
    return Normalizer(torch.zeros(obs_dim), torch.zeros(obs_dim)), Normalizer(torch.zeros(act_dim), torch.zeros(act_dim))


def dataset_actions(root: str | Path) -> Tensor:
    """Returns every frame's action (N, A) of the LeRobotDataset at `root`."""
    from rp1m_bench.dataset import open_dataset
    from rp1m_bench.dataset.frames import read_columns

    return torch.from_numpy(read_columns(open_dataset(Path(root)), [ACTION])[ACTION].astype("float32"))


class Rp1mPolicy(PreTrainedPolicy):
    """The shared wrapper; subclasses name the config class and the lerobot type."""

    config_class = Rp1mConfig
    name = "rp1m"

    def __init__(self, config: Rp1mConfig, dataset_stats: dict | None = None, dataset_meta=None, **kwargs) -> None:
        super().__init__(config)
        config.validate_features()
        self.config = config
        from policies import make_policy

        obs_norm, act_norm = _normalizers(config, dataset_stats)
        self.model = make_policy(config.project_policy, config.project_config(), obs_norm, act_norm)
        # True once the normalizers hold real stats: built from a dataset, or loaded with the weights
        self.register_buffer("has_stats", torch.tensor(dataset_stats is not None))
        self.fit_info: dict = {}
        if dataset_meta is not None and not config.pretrained_path:
            self.fit_info = self._fit_data(dataset_meta)
        self.ema_model, self._ema = None, None
        if config.ema_power > 0:
            self.ema_model = copy.deepcopy(self.model).requires_grad_(False)
            self.register_buffer("ema_step", torch.zeros((), dtype=torch.long))  # saved with the weights
            self._ema = make_ema(self.model.parameters(), config.ema_power)
            self._ema.shadow_params = list(self.ema_model.parameters())  # steps update ema_model in place
        self.reset()

    def _fit_data(self, dataset_meta) -> dict:
        """Fits what the project fits on data before training (BeT's bins) on the normalized actions."""
        from policies.base import Policy

        if type(self.model).fit_data is Policy.fit_data:
            return {}
        actions = self.model.action_normalizer(dataset_actions(dataset_meta.root))
        generator = torch.Generator().manual_seed(int(getattr(self.config, "kmeans_seed", 0)))
        info = self.model.fit_data(actions, generator)
        logger.info("%s: fitted on %d dataset actions: %s", self.name, len(actions), info)
        return info

    def _check_ready(self) -> None:
        if not bool(self.has_stats):
            raise RuntimeError(
                f"{self.name} has no normalization stats: build it with dataset_stats (lerobot's make_policy "
                "does) or load trained weights with from_pretrained"
            )

    # -- lerobot's PreTrainedPolicy API --------------------------------------------------------

    def get_optim_params(self) -> list[dict]:
        """The project's parameter groups (DP-T: no weight decay on norms, biases, embeddings)."""
        return self.model.parameter_groups()

    def reset(self) -> None:
        """Clears the observation history and the action queue; call it at each episode's start."""
        self._obs_queue: deque = deque(maxlen=self.config.n_obs_steps)
        self._action_queue: deque = deque(maxlen=self.config.n_action_steps)

    def forward(self, batch: dict[str, Tensor]) -> tuple[Tensor, dict]:
        """Returns the project's loss and its logs for a training batch (time dimensions included)."""
        self._check_ready()
        batch = {k: batch[k] for k in (OBS_STATE, OBS_ENV_STATE, ACTION)}
        for key in (OBS_STATE, OBS_ENV_STATE, ACTION):
            if batch[key].ndim == 2:  # a batch without delta timestamps: one step
                batch[key] = batch[key][:, None]
        obs, actions = self.model.training_batch(batch)
        return self.model.compute_loss(obs, actions)

    @torch.no_grad()
    def update(self) -> None:
        """One EMA step (lerobot-train calls this after each optimizer step); a no-op without EMA."""
        if self._ema is None:
            return
        self._ema.optimization_step = int(self.ema_step)  # resumed runs continue the schedule
        self._ema.step(self.model.parameters())
        self.ema_step += 1
        for shadow, buffer in zip(self.ema_model.buffers(), self.model.buffers(), strict=True):
            shadow.copy_(buffer)

    @property
    def acting_model(self):
        """The weights that act: the EMA copy when there is one, else the trained ones."""
        return self.ema_model if self.ema_model is not None else self.model

    def _observation(self, batch: dict[str, Tensor]) -> Tensor:
        return torch.cat([batch[OBS_STATE], batch[OBS_ENV_STATE]], dim=-1).float()

    @torch.no_grad()
    def predict_action_chunk(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """Returns the raw actions to execute (B, n_action_steps, A) for raw observations.

        Observations are (B, n_obs_steps, d) windows ending now, or (B, d) (repeated over the window,
        as at an episode's start).
        """
        self._check_ready()
        obs = self._observation(batch)
        if obs.ndim == 2:
            obs = obs[:, None].expand(-1, self.config.n_obs_steps, -1)
        return self.acting_model.predict_action_chunk(obs)

    @torch.no_grad()
    def select_action(self, batch: dict[str, Tensor], **kwargs) -> Tensor:
        """Returns one raw action (B, A), predicting a new chunk when the last one is spent."""
        self._check_ready()
        obs = self._observation(batch)
        if obs.ndim == 3:  # given as a window: the newest step
            obs = obs[:, -1]
        if not self._obs_queue:
            self._obs_queue.extend([obs] * self.config.n_obs_steps)
        else:
            self._obs_queue.append(obs)
        if not self._action_queue:
            chunk = self.acting_model.predict_action_chunk(torch.stack(list(self._obs_queue), dim=1))
            self._action_queue.extend(chunk.transpose(0, 1))
        return self._action_queue.popleft()


class Rp1mBcMlpPolicy(Rp1mPolicy):
    config_class = Rp1mBcMlpConfig
    name = "rp1m_bc_mlp"


class Rp1mBetPolicy(Rp1mPolicy):
    config_class = Rp1mBetConfig
    name = "rp1m_bet"


class Rp1mDpUPolicy(Rp1mPolicy):
    config_class = Rp1mDpUConfig
    name = "rp1m_dp_u"


class Rp1mDpTPolicy(Rp1mPolicy):
    config_class = Rp1mDpTConfig
    name = "rp1m_dp_t"
