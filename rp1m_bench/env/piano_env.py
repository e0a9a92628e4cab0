"""The RP1M task: two Shadow hands play one song; a dm_env.Environment on raw MuJoCo."""

from __future__ import annotations

from dataclasses import dataclass

import dm_env
import mujoco
import numpy as np
from dm_env import specs

from rp1m_bench.env import reward as rewards
from rp1m_bench.env.observation import LOOKAHEAD, observation_layout
from rp1m_bench.env.scene import (
    ACTION_DIM,
    FINGER_NAMES,
    KEY_ACTIVATION_THRESHOLD,
    SUSTAIN_THRESHOLD,
    Scene,
    advance,
    build_scene,
)
from rp1m_bench.music import Song, load_song
from rp1m_bench.music.goals import NUM_KEYS

FINGERING_REWARDS = ("ot", "human", "none")
# what one control step reads besides the controls (`offer_step` checks it has not changed)
STEP_INPUTS = int(mujoco.mjtState.mjSTATE_INTEGRATION) & ~int(mujoco.mjtState.mjSTATE_CTRL)


@dataclass(frozen=True)
class EnvConfig:
    """Task options; the defaults are RP1M's."""

    n_steps_lookahead: int = LOOKAHEAD
    fingering_reward: str = "ot"  # "ot" (discovered), "human" (the song's labels) or "none"
    disabled_fingers: tuple[int, ...] = ()  # finger numbers 0-9 (see FINGER_NAMES)
    initial_offset: float = 0.0  # hands start shifted along the keyboard by U(-x, x) metres

    def __post_init__(self) -> None:
        if self.fingering_reward not in FINGERING_REWARDS:
            raise ValueError(
                f"fingering_reward must be one of {FINGERING_REWARDS}, got {self.fingering_reward!r}"
            )
        bad = [f for f in self.disabled_fingers if not 0 <= f < 10]
        if bad:
            raise ValueError(f"disabled_fingers must be finger numbers 0-9, got {bad}")


def parse_fingers(names: str | tuple) -> tuple[int, ...]:
    """Returns finger numbers from names like 'rh_little,lh_little' or numbers like '4,9'."""
    items = names.split(",") if isinstance(names, str) else list(names)
    out = []
    for item in (str(i).strip() for i in items):
        if not item:
            continue
        if item.isdigit():
            out.append(int(item))
        elif item in FINGER_NAMES:
            out.append(FINGER_NAMES.index(item))
        else:
            raise ValueError(f"unknown finger {item!r}; use 0-9 or one of {FINGER_NAMES}")
    return tuple(sorted(set(out)))


class PianoEnv(dm_env.Environment):
    """Bimanual piano playing of one song at a time, RP1M's configuration.

    Action (39): right hand's 19 position targets, left hand's 19, sustain in [0, 1].
    Observation (1144): see `observation_layout`. After each step, `fingering` holds the key
    (0-87) that the OT assignment gave each of the 10 fingers, or -1: the discovered fingering.
    """

    def __init__(
        self,
        song: Song | str | None = None,
        config: EnvConfig | None = None,
        seed: int | None = None,
        scene: Scene | None = None,
    ) -> None:
        self.config = config or EnvConfig()
        self.scene = scene or build_scene()
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        self._rng = np.random.default_rng(seed)
        self._layout = observation_layout(self.config.n_steps_lookahead)
        self._obs_size = max(s.stop for s in self._layout.values())
        self._root_pos = self.model.body_pos[self.scene.hand_root_body].copy()
        enabled = [f for f in range(10) if f not in self.config.disabled_fingers]
        self._enabled_fingers = np.asarray(enabled, dtype=np.int64)
        for finger in self.config.disabled_fingers:  # a disabled finger passes through the keys
            geoms = self.scene.finger_geoms[finger]
            self.model.geom_contype[geoms] = 0
            self.model.geom_conaffinity[geoms] = 0
        self._key_max = self.scene.key_range[:, 1]
        self._forearm_mask = np.zeros((2, self.model.ngeom), dtype=bool)
        for side, geoms in enumerate(self.scene.forearm_geoms):
            self._forearm_mask[side, geoms] = True
        self.song: Song | None = None
        if song is not None:
            self.set_song(song)
        self._reset_state()

    # -- song -------------------------------------------------------------------------------

    def set_song(self, song: Song | str) -> None:
        """Makes the next episode play `song` (a Song or a song id)."""
        song = load_song(song) if isinstance(song, str) else song
        if self.config.fingering_reward == "human" and not song.has_fingering:
            raise ValueError(f"{song.id}: fingering_reward='human' needs a song with human fingering")
        lookahead = self.config.n_steps_lookahead
        table = np.zeros((song.n_steps + lookahead + 1, NUM_KEYS + 1))
        table[: song.n_steps, :NUM_KEYS] = song.notes
        table[: song.n_steps, NUM_KEYS] = song.sustain
        self.song = song
        self._goal_table = table

    # -- dm_env ------------------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> dm_env.TimeStep:
        if self.song is None:
            raise RuntimeError("PianoEnv.reset: no song set; pass one to PianoEnv(...) or set_song")
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        offset = (
            self._rng.uniform(-self.config.initial_offset, self.config.initial_offset)
            if self.config.initial_offset > 0
            else 0.0
        )
        m.body_pos[self.scene.hand_root_body] = self._root_pos + np.array([0.0, offset, 0.0])
        mujoco.mj_forward(m, d)
        self._reset_state()
        self._update_piano(0.0)
        return dm_env.restart(self._observation())

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        if self._t >= self.song.n_steps:
            return self.reset()
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (ACTION_DIM,):
            raise ValueError(f"action must have shape ({ACTION_DIM},), got {action.shape}")
        m, d = self.model, self.data
        d.ctrl[self.scene.hand_actuators] = action[:-1]
        offer, self._offer = self._offer, None
        if offer is not None and np.array_equal(d.ctrl, offer[1].ctrl) and np.array_equal(self._step_inputs(), offer[0]):
            mujoco.mj_copyData(d, m, offer[1])  # the same step, already simulated
            self.adopted_steps += 1
        else:
            advance(m, d)
        self._update_piano(float(action[-1]))
        reward = self._reward(self._goal_table[self._t])
        self._t += 1
        obs = self._observation()
        if self._t >= self.song.n_steps:
            return dm_env.truncation(reward, obs)
        return dm_env.transition(reward, obs)

    def offer_step(self, after: mujoco.MjData) -> None:
        """Offers `after`: the outcome of `scene.advance` on a copy of the current state with the
        hand controls the next `step` may be asked for (the expert's search has simulated them).
        The next `step` adopts it when asked for exactly those controls from an unchanged state,
        and simulates otherwise (an action with noise, another actor's, a pushed state); either
        way the result is the same bits. Only that next step may use it."""
        self._offer = (self._step_inputs(), after)

    def _step_inputs(self) -> np.ndarray:
        state = np.empty(mujoco.mj_stateSize(self.model, STEP_INPUTS))
        mujoco.mj_getState(self.model, self.data, state, STEP_INPUTS)
        return state

    def observation_spec(self) -> specs.Array:
        return specs.Array((self._obs_size,), np.float64, name="observation")

    def action_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray(
            (ACTION_DIM,), np.float64, self.scene.action_low, self.scene.action_high, name="action"
        )

    # -- state the evaluator and experts read -------------------------------------------------

    @property
    def step_index(self) -> int:
        """Returns how many control steps of the song have been played."""
        return self._t

    @property
    def key_activation(self) -> np.ndarray:
        """Returns (88,) bool: keys within 0.5 deg of fully down after the last step."""
        return self._activation

    @property
    def sustain_activation(self) -> bool:
        return self._sustain >= SUSTAIN_THRESHOLD

    @property
    def fingering(self) -> np.ndarray:
        """Returns (10,) int: the key each finger was assigned at the last step, or -1."""
        return self._fingering

    @property
    def reward_terms(self) -> dict[str, float]:
        """Returns the last step's reward terms by name."""
        return dict(self._terms)

    def observation_dict(self, observation: np.ndarray) -> dict[str, np.ndarray]:
        """Returns the flat observation split into its named parts."""
        return {name: observation[s] for name, s in self._layout.items()}

    def hold_action(self) -> np.ndarray:
        """Returns the action that holds the hands where they are, sustain released."""
        targets = self.data.actuator_length[self.scene.hand_actuators]
        return np.clip(np.append(targets, 0.0), self.scene.action_low, self.scene.action_high)

    # -- internals ----------------------------------------------------------------------------

    def _reset_state(self) -> None:
        self._t = 0
        self._offer = None
        self.adopted_steps = 0  # steps that adopted an `offer_step` instead of simulating
        self._state = np.zeros(NUM_KEYS)
        self._activation = np.zeros(NUM_KEYS, dtype=bool)
        self._sustain = 0.0
        self._fingering = np.full(10, -1, dtype=np.int64)
        self._terms: dict[str, float] = {}

    def _update_piano(self, sustain: float) -> None:
        qpos = self.data.qpos[self.scene.key_qpos]
        self._state = np.clip(qpos, self.scene.key_range[:, 0], self._key_max)
        self._activation = np.abs(self._state - self._key_max) <= KEY_ACTIVATION_THRESHOLD
        self._sustain = sustain

    def _observation(self) -> np.ndarray:
        d, lay, scene = self.data, self._layout, self.scene
        obs = np.empty(self._obs_size)
        t, n = self._t, self.config.n_steps_lookahead + 1
        obs[lay["goal"]] = self._goal_table[t : t + n].ravel()
        obs[lay["piano/state"]] = self._state / self._key_max
        obs[lay["piano/sustain_state"]] = self._sustain
        joints = d.qpos[scene.hand_qpos]
        obs[lay["rh_shadow_hand/joints_pos"]] = joints[:23]
        obs[lay["lh_shadow_hand/joints_pos"]] = joints[23:]
        tips = d.site_xpos[scene.fingertip_site].ravel()
        obs[lay["rh_shadow_hand/fingertip_positions"]] = tips[:15]
        obs[lay["lh_shadow_hand/fingertip_positions"]] = tips[15:]
        return obs

    def _reward(self, goal: np.ndarray) -> float:
        d, scene = self.data, self.scene
        goal_keys = goal[:NUM_KEYS] > 0
        due = np.flatnonzero(goal_keys)
        key_points = scene.press_points(d, due)
        tips = d.site_xpos[scene.fingertip_site]
        ot, assignment = rewards.ot_fingering(
            key_points, tips[self._enabled_fingers], self._enabled_fingers
        )
        self._fingering = np.full(10, -1, dtype=np.int64)
        matched = assignment >= 0
        self._fingering[assignment[matched]] = due[matched]
        terms = {
            "key_press": rewards.key_press(goal_keys, self._state / self._key_max, self._activation),
            "sustain": rewards.sustain(goal[NUM_KEYS], float(self.sustain_activation)),
            "forearm": 0.0 if self._forearms_collide() else rewards.FOREARM_REWARD,
            "energy": rewards.energy(
                d.actuator_force[scene.hand_actuators], d.actuator_velocity[scene.hand_actuators]
            ),
        }
        if self.config.fingering_reward == "ot":
            terms["fingering"] = ot
        elif self.config.fingering_reward == "human":
            labels = self.song.fingering[self._t, due]
            labelled = labels >= 0
            terms["fingering"] = rewards.human_fingering(key_points[labelled], tips[labels[labelled]])
        self._terms = terms
        return float(sum(terms.values()))

    def _forearms_collide(self) -> bool:
        ncon = self.data.ncon
        if ncon == 0:
            return False
        contact = self.data.contact
        pairs = contact.geom[contact.dist <= 1e-8]  # robopianist's collision margin
        right, left = self._forearm_mask[0][pairs], self._forearm_mask[1][pairs]
        return bool(((right[:, 0] & left[:, 1]) | (right[:, 1] & left[:, 0])).any())
