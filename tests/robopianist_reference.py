"""Stock robopianist in RP1M's settings, as the reference our environment and metric must match."""

from __future__ import annotations

import numpy as np


def stock_env(piece: str = "TwinkleTwinkleRousseau", seed: int = 0, human_fingering: bool = False,
              our_solver: bool = True):
    """Returns robopianist's own PianoWithShadowHands, wrapped in its MidiEvaluationWrapper; with
    `human_fingering`, its reward includes robopianist's own human-fingering term (the piece's labels).
    With `our_solver` (default), it solves constraints as our scene does (`scene.set_solver_options`),
    sleep aside, so that it and `our_env_without_sleep` step to the same bits; off, it runs mujoco's
    defaults, as robopianist does."""
    from mujoco_utils import composer_utils
    from robopianist import music
    from robopianist.suite.tasks import piano_with_shadow_hands
    from robopianist.wrappers.evaluation import MidiEvaluationWrapper

    from rp1m_bench.env.scene import set_solver_options

    task = piano_with_shadow_hands.PianoWithShadowHands(
        midi=music.load(piece, stretch=1.25),
        n_steps_lookahead=10,
        trim_silence=True,
        gravity_compensation=True,
        reduced_action_space=True,
        disable_fingering_reward=not human_fingering,  # the OT term is not in the 1.0.10 release
        disable_colorization=True,
        disable_hand_collisions=True,
        change_color_on_activation=False,
    )
    for hand in (task.right_hand, task.left_hand):
        hand.observables.fingertip_positions.enabled = True
    if our_solver:
        set_solver_options(task.root_entity.mjcf_model)
        # dm_control runs mj_forward between control steps (a read after a write: robopianist sets
        # the keys' rgba after every substep, colours off or not), and with sleeping islands
        # mj_forward is not idempotent (its collision pass wakes the keys fingers touch): the two
        # step alike only with sleep off, which the parity tests set on both (our_env_without_sleep)
        task.root_entity.mjcf_model.option.flag.sleep = "disable"
    env = composer_utils.Environment(
        task=task, random_state=seed, strip_singleton_obs_buffer_dim=True, legacy_step=True
    )
    return MidiEvaluationWrapper(env)


def our_env_without_sleep(env):
    """Returns our env with mujoco's sleep off, as the reference steps (see `stock_env`)."""
    import mujoco

    env.model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    return env


def rollout(env, actions: np.ndarray):
    """Returns per-step observations (dicts), rewards and key activations of the stock env."""
    env.reset()
    observations, rewards, activations = [], [], []
    for action in actions:
        ts = env.step(action)
        observations.append({k: np.array(v) for k, v in ts.observation.items()})
        rewards.append(ts.reward)
        activations.append(env.task.piano.activation.copy())
        if ts.last():
            break
    return observations, np.asarray(rewards), np.asarray(activations)
