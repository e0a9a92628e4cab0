"""The piano and two Shadow hands, built from robopianist's models and compiled once.

robopianist's composer entities assemble the MJCF (stage, 88-key piano, Shadow hands E3M5 with
RoboPianist's reduced action space and gravity compensation); from then on the simulation runs on
a raw `mujoco.MjModel`, with index tables precomputed here, so that a control step costs little
more than its ten physics steps.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np
from dm_control import mjcf
from dm_control.mjcf import commit_defaults

from rp1m_bench.music.goals import RP1M

PHYSICS_TIMESTEP = 0.005
CONTROL_TIMESTEP = RP1M.control_timestep  # 0.05 s: the goals' step is the control step
N_SUBSTEPS = round(CONTROL_TIMESTEP / PHYSICS_TIMESTEP)
KEY_ACTIVATION_THRESHOLD = 0.00872665  # rad (0.5 deg): robopianist's pressed-key threshold
SUSTAIN_THRESHOLD = 0.5
SLEEP_TOLERANCE = 1e-5  # mujoco's opt.sleep_tolerance (its default 1e-3 can leave released keys down)
N_HAND_ACTUATORS = 19  # per hand: RoboPianist's reduced action space (THJ5, THJ1, LFJ5 removed)
ACTION_DIM = 2 * N_HAND_ACTUATORS + 1  # both hands, then the sustain pedal
FINGER_NAMES = tuple(
    f"{hand}_{finger}"
    for hand in ("rh", "lh")
    for finger in ("thumb", "index", "middle", "ring", "little")
)


@dataclass(frozen=True)
class HandLayout:
    """Where each actuator sits within one hand's N_HAND_ACTUATORS (the same for both hands),
    read from the model's actuator names ("A_WRJ1", "A_FFJ3", "forearm_tx", ...)."""

    names: tuple[str, ...]

    @classmethod
    def from_actuator_names(cls, names: tuple[str, ...]) -> "HandLayout":
        """Returns the layout of one hand's actuators, named as in the model ('rh_shadow_hand/rh_A_WRJ2')."""
        leaves = []
        for name in names:
            leaf = name.rpartition("/")[2]
            hand = name.partition("_")[0]
            leaves.append(leaf.removeprefix(f"{hand}_"))
        return cls(tuple(leaves))

    def index(self, name: str) -> int:
        return self.names.index(name)

    @property
    def wrist_deviation(self) -> int:
        return self.index("A_WRJ2")

    @property
    def wrist_pitch(self) -> int:
        return self.index("A_WRJ1")

    @property
    def forearm_tx(self) -> int:
        return self.index("forearm_tx")

    @property
    def forearm_ty(self) -> int:
        return self.index("forearm_ty")

    def finger(self, f: int) -> tuple[int, int, int]:
        """Returns finger f's (0 thumb .. 4 little) actuators: (J4, J3, the coupled distal J2 | J1+J0)."""
        if f == 0:
            return tuple(self.index(f"A_THJ{j}") for j in (4, 3, 2))
        prefix = "FMRL"[f - 1]
        return tuple(self.index(f"A_{prefix}FJ{j}") for j in (4, 3, 0))

    def flexion(self, f: int) -> tuple[int, int]:
        """Returns finger f's two flexion actuators (J3 and the distal one)."""
        return self.finger(f)[1:]


@dataclass(frozen=True)
class Scene:
    """A compiled piano-and-hands model and where its parts live in MjModel/MjData arrays.

    Hands are ordered [right, left]; fingers 0-4 are the right thumb..little, 5-9 the left.
    """

    model: mujoco.MjModel
    key_qpos: np.ndarray  # (88,) qpos address of each key's hinge
    key_range: np.ndarray  # (88, 2) hinge range
    key_geom: np.ndarray  # (88,) the key's geom
    key_press_offset: np.ndarray  # (88, 3) press point relative to the key geom's centre
    hand_qpos: np.ndarray  # (46,) right hand's 23 joints then the left's
    fingertip_site: np.ndarray  # (10,) fingertip sites
    hand_actuators: np.ndarray  # (38,) right hand's 19 actuators then the left's
    action_low: np.ndarray  # (39,) including sustain in [0, 1]
    action_high: np.ndarray
    forearm_geoms: tuple[np.ndarray, np.ndarray]  # collision geoms of each forearm body
    finger_geoms: tuple[np.ndarray, ...]  # (10,) geoms of each finger's links
    hand_root_body: np.ndarray  # (2,) body moved to shift a hand's start position
    joint_names: tuple[str, ...]  # (46,)
    actuator_names: tuple[str, ...]  # (38,)
    hand_layout: HandLayout  # each hand's actuators by name

    def press_points(self, data: mujoco.MjData, keys=slice(None)) -> np.ndarray:
        """Returns where `keys` (all 88 by default) are pressed in data's current pose, world frame."""
        return data.geom_xpos[self.key_geom[keys]] + self.key_press_offset[keys]


def advance(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Advances `data` one control step under its current controls, as dm_control's legacy
    stepping does (kinematics up to date with qpos afterwards). The env steps with it and the
    expert's one-step search predicts with it, so the two give the same bits from the same state."""
    mujoco.mj_step2(model, data)
    if N_SUBSTEPS > 1:
        mujoco.mj_step(model, data, N_SUBSTEPS - 1)
    mujoco.mj_step1(model, data)


@functools.lru_cache(maxsize=1)
def _build_mjcf():
    from robopianist.models.arenas import stage
    from robopianist.suite.tasks import base

    task = base.PianoTask(
        arena=stage.Stage(),
        gravity_compensation=True,
        reduced_action_space=True,
        change_color_on_activation=False,
        physics_timestep=PHYSICS_TIMESTEP,
        control_timestep=CONTROL_TIMESTEP,
    )
    hands = (task.right_hand, task.left_hand)
    for hand in hands:  # no hand-hand collisions: same contype, no conaffinity (piano has both)
        for geom in hand.mjcf_model.find_all("geom"):
            commit_defaults(geom, ["contype", "conaffinity"])
            if geom.contype == 0 and geom.conaffinity == 0:
                continue
            geom.conaffinity = 0
            geom.contype = 1
    set_solver_options(task.root_entity.mjcf_model)
    # Nothing here reads sensordata; the hands' 132 sensors (46 joint torques need the
    # post-constraint RNE) do not feed back into the dynamics: off, every rollout is the same bits
    # (the stock-task parity test keeps its sensors on) for 0.92x the env's CPU and 0.96x the
    # expert's (median per song, first 50 pool songs; benchmarks/results/physics_sensor_pool50.json).
    task.root_entity.mjcf_model.option.flag.sensor = "disable"
    return task


def set_solver_options(mjcf_model) -> None:
    """Sets the constraint solver's options on a piano MJCF (ours, and the stock reference's).

    MuJoCo 4's sleeping islands: a key at rest (its island) is frozen (no kinematics, no constraint
    rows) until a finger touches it; the hands never sleep. Sleep needs
    islands, which alone cost more than they save here (each key resting on its joint limit is an
    island of its own: the env 1.44x, the expert's cached rollout 1.16x on the first 50 pool songs;
    physics_islands_pool50_amd.json).
    At SLEEP_TOLERANCE, against islands and sleep off, side by side on the first 50 pool songs: F1
    the same within the noise, the env alone 0.82x and the expert's cached rollout 0.85x the CPU
    (benchmarks/results/physics_sleep1e5_pool50.json). At mujoco's default tolerance (1e-3) a key a
    finger held still falls asleep where the finger leaves it and stays down (F1 -0.014,
    physics_sleep_pool25.json); at 1e-5 a released key's first substep under its spring is too fast
    to sleep (tests/test_env.py pins it). Under sleep mj_forward is not idempotent (its collision
    pass wakes what fingers touch) and qpos/qvel are not the whole state: nothing between steps calls
    mj_forward, and the search copies MjData whole (mj_copyData), so it still predicts the env's step."""
    mjcf_model.option.flag.sleep = "enable"
    mjcf_model.option.sleep_tolerance = SLEEP_TOLERANCE


@functools.lru_cache(maxsize=1)
def key_press_points() -> np.ndarray:
    """Returns the 88 keys' press points at rest (88, 3), world coordinates: the keyboard runs along y."""
    scene = build_scene()
    data = mujoco.MjData(scene.model)
    mujoco.mj_kinematics(scene.model, data)
    points = scene.press_points(data)
    points.flags.writeable = False
    return points


@functools.lru_cache(maxsize=1)
def key_down_fraction() -> np.ndarray:
    """Returns, per key, the normalized position (0 up, 1 at its stop) above which RoboPianist
    counts the key as pressed: within KEY_ACTIVATION_THRESHOLD of its maximum angle."""
    fraction = 1.0 - KEY_ACTIVATION_THRESHOLD / build_scene().key_range[:, 1]
    fraction.flags.writeable = False
    return fraction


def build_scene() -> Scene:
    """Returns a freshly compiled scene (each environment owns its model)."""
    task = _build_mjcf()
    physics = mjcf.Physics.from_mjcf_model(task.root_entity.mjcf_model)
    model = physics.model.ptr
    model.opt.timestep = PHYSICS_TIMESTEP
    hands = (task.right_hand, task.left_hand)
    piano = task.piano

    key_geom = np.asarray(physics.bind(piano._key_geoms).element_id)
    size = model.geom_size[key_geom]
    offset = np.zeros((len(key_geom), 3))
    offset[:, 0] = 0.35 * size[:, 0]  # toward the key's free front end
    offset[:, 2] = 0.5 * size[:, 2]  # on its top surface

    hand_actuators = np.concatenate([physics.bind(h.actuators).element_id for h in hands])
    ctrl_range = model.actuator_ctrlrange[hand_actuators]

    def body_geoms(body_ids) -> np.ndarray:
        return np.flatnonzero(np.isin(model.geom_bodyid, body_ids))

    def finger_bodies(tip_body: int) -> list[int]:
        chain = [tip_body]
        while not mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.body_parentid[chain[-1]]).endswith("palm"):
            chain.append(int(model.body_parentid[chain[-1]]))
        return chain

    names = tuple(a.full_identifier for h in hands for a in h.actuators)
    layout = HandLayout.from_actuator_names(names[:N_HAND_ACTUATORS])
    if len(names) != 2 * N_HAND_ACTUATORS or HandLayout.from_actuator_names(names[N_HAND_ACTUATORS:]) != layout:
        raise RuntimeError(f"robopianist's hands have actuators {names}, not {N_HAND_ACTUATORS} each in one layout")
    tips = [int(i) for h in hands for i in physics.bind(h.fingertip_bodies).element_id]
    forearm_bodies = [int(physics.bind(h.root_body).element_id) for h in hands]
    return Scene(
        model=model,
        key_qpos=np.asarray(physics.bind(piano.joints).qposadr),
        key_range=np.asarray(model.jnt_range[physics.bind(piano.joints).element_id]),
        key_geom=key_geom,
        key_press_offset=offset,
        hand_qpos=np.concatenate([physics.bind(h.joints).qposadr for h in hands]),
        fingertip_site=np.concatenate([physics.bind(h.fingertip_sites).element_id for h in hands]),
        hand_actuators=hand_actuators,
        action_low=np.append(ctrl_range[:, 0], 0.0),
        action_high=np.append(ctrl_range[:, 1], 1.0),
        forearm_geoms=tuple(
            np.intersect1d(body_geoms([b]), np.flatnonzero(model.geom_contype | model.geom_conaffinity))
            for b in forearm_bodies
        ),
        finger_geoms=tuple(body_geoms(finger_bodies(tip)) for tip in tips),
        hand_root_body=np.asarray(forearm_bodies),
        joint_names=tuple(j.full_identifier for h in hands for j in h.joints),
        actuator_names=names,
        hand_layout=layout,
    )
