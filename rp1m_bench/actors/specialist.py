"""`specialist:PATH`: a trained OT-DroQ specialist (the folder `rp1m-bench specialist train` wrote),
and `GreedyActor`, any DroQ agent's deterministic actor, which the trainer evaluates with."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from safetensors.torch import load_file

from rp1m_bench.errors import ActorError
from rp1m_bench.experts.droq.agent import DroQ, DroQConfig

WEIGHTS_FILE, META_FILE = "specialist.safetensors", "specialist.json"


class ActionScale:
    """Maps the agent's [-1, 1] actions to the env's bounds."""

    def __init__(self, env) -> None:
        spec = env.action_spec()
        self.low, self.high = spec.minimum, spec.maximum

    def to_env(self, a: np.ndarray) -> np.ndarray:
        return self.low + (np.clip(a, -1, 1) + 1) * 0.5 * (self.high - self.low)


class GreedyActor:
    """A DroQ agent's deterministic actor as an evaluation/collection actor."""

    name = "specialist"

    def __init__(self, agent: DroQ) -> None:
        self.agent = agent

    def reset(self, env, seed: int) -> None:
        self._scale = ActionScale(env)

    def act(self, observation: np.ndarray) -> np.ndarray:
        return self._scale.to_env(self.agent.act(observation, deterministic=True))


class SpecialistActor(GreedyActor):
    """A trained specialist loaded from the folder the trainer wrote (or its specialist.json)."""

    def __init__(self, path: str | Path) -> None:
        path = Path(path)
        meta_path = path / META_FILE if path.is_dir() else path.with_suffix(".json")
        weights = meta_path.with_suffix(".safetensors")
        if not meta_path.is_file() or not weights.is_file():
            raise ActorError(f"{path}: no {META_FILE} + {WEIGHTS_FILE} there; train one first")
        self.meta = json.loads(meta_path.read_text())
        agent = DroQ(self.meta["obs_dim"], self.meta["act_dim"], DroQConfig.from_dict(self.meta["config"]))
        agent.actor.load_state_dict(load_file(str(weights)))
        agent.actor.eval()
        super().__init__(agent)


def make_specialist_actor(arg: str) -> SpecialistActor:
    if not arg:
        raise ActorError("specialist actors need a path: --actor specialist:runs/twinkle")
    return SpecialistActor(arg)
