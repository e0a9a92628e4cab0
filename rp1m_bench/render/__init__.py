"""See and hear a performance: an MP4 with the pressed keys' sound, a piano roll, the fingering.

From Python: `perf = record(song, actor)`, then `piano_roll(perf)` / `fingering_figure(perf)`
return matplotlib Figures, and `render(song, actor, out)` writes all three files.
"""

from __future__ import annotations

from pathlib import Path

from rp1m_bench.atomic import write_json
from rp1m_bench.render import audio as sound
from rp1m_bench.render.figures import fingering_figure, piano_roll, save, struck_notes
from rp1m_bench.render.performance import Performance, RendererMissing, record
from rp1m_bench.render.video import write_mp4


def render(song_id: str, actor: str, out: Path, seed: int = 0, video: bool = True, width: int = 640,
           height: int = 360, camera: str = "piano/back", max_steps: int | None = None, midi_dir=None,
           progress: bool = True) -> dict:
    """Writes performance.mp4 (with sound), piano_roll.png, fingering.png and performance.json to `out`.

    A missing renderer or synthesizer is reported in the returned `problems` (with what to install);
    the other outputs are still written.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    perf = record(song_id, actor, seed, frames=video, width=width, height=height, camera=camera,
                  max_steps=max_steps, midi_dir=midi_dir, progress=progress)
    written, problems = {}, []
    written["piano_roll"] = str(save(piano_roll(perf), out / "piano_roll.png"))
    written["fingering"] = str(save(fingering_figure(perf), out / "fingering.png"))
    if video and perf.frames:
        try:
            audio = sound.synthesize(perf.pressed, perf.sustain, perf.control_timestep, perf.duration)
        except sound.SynthesizerMissing as exc:
            audio = None
            problems.append(str(exc))
        fps = round(1 / perf.control_timestep)
        written["video"] = str(write_mp4(out / "performance.mp4", perf.frames, fps, audio))
    elif video:
        problems.append(perf.frame_error or "no frames rendered")
    summary = {"song": perf.song_id, "actor": perf.actor, "seed": perf.seed, "steps": len(perf.pressed),
               "metrics": perf.metrics, "notes": struck_notes(perf), "files": written, "problems": problems}
    write_json(out / "performance.json", summary)
    summary["files"]["summary"] = str(out / "performance.json")
    return summary


__all__ = ["Performance", "RendererMissing", "fingering_figure", "piano_roll", "record", "render", "struck_notes"]
