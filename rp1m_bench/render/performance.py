"""A recorded performance: what an actor played on a song, step by step, with optional frames.

Frames are rendered offscreen with MuJoCo (EGL, else OSMesa: no display needed), at the control
rate (20 fps), keys coloured as they sound: green when pressed and due, red when pressed and not
due, pale blue when due and not pressed.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from rp1m_bench.actors import make_actor
from rp1m_bench.env import EnvConfig, PianoEnv
from rp1m_bench.errors import Rp1mError
from rp1m_bench.evaluation import metrics
from rp1m_bench.music import load_song
from rp1m_bench.play import episode_seed, rollout
from rp1m_bench.progress import progress_bar

PRESSED_RIGHT = (0.2, 0.75, 0.3, 1.0)
PRESSED_WRONG = (0.9, 0.2, 0.2, 1.0)
DUE_MISSED = (0.55, 0.75, 1.0, 1.0)


class RendererMissing(Rp1mError):
    """No offscreen OpenGL for MuJoCo."""


@dataclass
class Performance:
    song_id: str
    actor: str
    seed: int
    notes: np.ndarray  # (T, 88) keys due
    sustain_due: np.ndarray  # (T,)
    pressed: np.ndarray  # (T, 88) keys down after each step
    sustain: np.ndarray  # (T,)
    fingering: np.ndarray  # (T, 10) key each finger was assigned (OT), -1 none
    fingertips: np.ndarray  # (T, 10, 3) fingertip positions after each step
    key_positions: np.ndarray  # (88, 3) press points of the keys
    control_timestep: float
    metrics: dict = field(default_factory=dict)
    frames: list[np.ndarray] = field(default_factory=list)  # (H, W, 3) uint8, one per step
    frame_error: str | None = None  # why there are no frames, when there are none

    @property
    def duration(self) -> float:
        return len(self.pressed) * self.control_timestep


def offscreen_backend() -> str:
    """Returns the MUJOCO_GL backend to render with: egl unless set (glfw needs a display)."""
    return os.environ.get("MUJOCO_GL") or ("glfw" if os.environ.get("DISPLAY") else "egl")


def make_renderer(model, width: int, height: int):
    """Returns a MuJoCo offscreen renderer; raises RendererMissing saying what to install or set.

    MuJoCo picks its OpenGL backend from MUJOCO_GL when it is first imported: `rp1m-bench render`
    sets egl itself; from Python, set MUJOCO_GL=egl (or osmesa) before importing mujoco.
    """
    import mujoco

    backend = os.environ.get("MUJOCO_GL")
    if backend in (None, "", "glfw") and not os.environ.get("DISPLAY"):
        raise RendererMissing(
            "MuJoCo was imported without an offscreen backend and there is no display: set MUJOCO_GL=egl "
            "(Debian: libegl1 libgl1-mesa-dri) or MUJOCO_GL=osmesa (libosmesa6) before importing mujoco"
        )
    try:
        return mujoco.Renderer(model, height, width)
    except Exception as exc:  # the backend's library is missing or has no usable device
        raise RendererMissing(
            f"MuJoCo could not render offscreen with MUJOCO_GL={backend} ({type(exc).__name__}: {exc}); install "
            "EGL (Debian: libegl1 libgl1-mesa-dri) or OSMesa (libosmesa6 with MUJOCO_GL=osmesa)"
        ) from None


def record(song_id: str, actor_spec: str, seed: int = 0, frames: bool = True, width: int = 640,
           height: int = 360, camera: str = "piano/back", max_steps: int | None = None,
           midi_dir=None, progress: bool = True) -> Performance:
    """Plays `actor_spec` on `song_id` with the shared evaluator's rollout and returns the performance
    (frames too, when it can render)."""
    song = load_song(song_id, midi_dir=midi_dir)
    env = PianoEnv(song, EnvConfig())
    steps = song.n_steps if max_steps is None else min(song.n_steps, max_steps)
    seed_of_episode = episode_seed(seed, song_id)
    renderer, frame_error = None, None
    if frames:
        try:
            renderer = make_renderer(env.model, width, height)
        except RendererMissing as exc:
            frame_error = str(exc)
    scene = env.scene
    colours = env.model.geom_rgba[scene.key_geom].copy()
    env.reset(seed=seed_of_episode)
    key_positions = scene.press_points(env.data)  # at rest, as the OT reward
    fingertips, images = np.zeros((steps, 10, 3)), []

    label = f"render {song_id}" if renderer else f"play {song_id}"
    with progress_bar(progress, label, steps) as advance:
        def after_step(env: PianoEnv, t: int) -> None:
            fingertips[t] = env.data.site_xpos[scene.fingertip_site]
            if renderer is not None:
                rgba = colours.copy()
                due, down = song.notes[t], env.key_activation
                rgba[down & due] = PRESSED_RIGHT
                rgba[down & ~due] = PRESSED_WRONG
                rgba[~down & due] = DUE_MISSED
                env.model.geom_rgba[scene.key_geom] = rgba
                renderer.update_scene(env.data, camera=camera)
                images.append(renderer.render().copy())
            advance()

        try:
            episode = rollout(env, make_actor(actor_spec), seed_of_episode, on_step=after_step, max_steps=steps)
        finally:
            env.model.geom_rgba[scene.key_geom] = colours
            if renderer is not None:
                renderer.close()
    out = Performance(
        song.id, actor_spec, seed_of_episode, song.notes[:steps], song.sustain[:steps], episode.pressed,
        episode.sustain, episode.fingering, fingertips, key_positions, song.control_timestep,
        frames=images, frame_error=frame_error,
    )
    out.metrics = metrics.episode_metrics(out.pressed, out.notes, out.sustain, out.sustain_due, song.control_timestep)
    return out
