"""gymnasium interface: `gymnasium.make("rp1m/Piano-v0", song=...)` and parallel vector envs.

`import rp1m_bench` registers the id.
"""

from __future__ import annotations

from typing import Sequence

import gymnasium
import numpy as np

from rp1m_bench.env.piano_env import EnvConfig, PianoEnv

ENV_ID = "rp1m/Piano-v0"


class PianoGymEnv(gymnasium.Env):
    """PianoEnv as a gymnasium.Env. Episodes end by truncation when the song ends.

    With `songs`, each reset plays the next one in turn; `reset(options={"song": id})` picks one.
    `info` carries the discovered `fingering`, `key_activation`, `reward_terms` and `song`.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        song: str | None = None,
        songs: Sequence[str] | None = None,
        config: EnvConfig | None = None,
        **config_kwargs,
    ) -> None:
        if config is None:
            config = EnvConfig(**config_kwargs)
        self._songs = list(songs or ([song] if song else []))
        if not self._songs:
            raise ValueError("PianoGymEnv needs a song id (song=...) or a list of them (songs=[...])")
        self._next = 0
        self.env = PianoEnv(self._songs[0], config=config)
        spec = self.env.action_spec()
        self.action_space = gymnasium.spaces.Box(spec.minimum, spec.maximum, dtype=np.float64)
        size = self.env.observation_spec().shape
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, size, dtype=np.float64)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        song = (options or {}).get("song")
        if song is None:
            song = self._songs[self._next % len(self._songs)]
            self._next += 1
        if self.env.song is None or self.env.song.id != song:
            self.env.set_song(song)
        ts = self.env.reset(seed=int(self.np_random.integers(2**31)))
        return ts.observation, self._info()

    def step(self, action):
        ts = self.env.step(np.asarray(action, dtype=np.float64))
        return ts.observation, float(ts.reward), False, bool(ts.last()), self._info()

    def _info(self) -> dict:
        return {
            "song": self.env.song.id,
            "fingering": self.env.fingering.copy(),
            "key_activation": self.env.key_activation.copy(),
            "reward_terms": self.env.reward_terms,
        }


def make_vector_env(songs: Sequence[str], num_envs: int, asynchronous: bool = True, **kwargs):
    """Returns `num_envs` environments stepping in parallel processes, songs dealt round-robin."""
    shares = [list(songs[i::num_envs]) or [songs[i % len(songs)]] for i in range(num_envs)]
    fns = [lambda s=s: PianoGymEnv(songs=s, **kwargs) for s in shares]
    if asynchronous:
        return gymnasium.vector.AsyncVectorEnv(fns, context="spawn")
    return gymnasium.vector.SyncVectorEnv(fns)
