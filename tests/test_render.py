"""Rendering a performance: video frames and duration, sound when keys sound, figures, and what
happens when the renderer or the synthesizer is missing."""

import json

import numpy as np
import pytest
from conftest import write_midi

from rp1m_bench.render import fingering_figure, piano_roll, record, render, struck_notes
from rp1m_bench.render.video import probe

STEPS = 60  # the expert reaches the keys after ~2 s here


@pytest.fixture(scope="module")
def song_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("midi")
    melody = [0, 2, 4, 5, 7, 5, 4, 2]
    write_midi(root / "tune.mid", [(62 + melody[k], 0.5 * k, 0.5 * k + 0.45) for k in range(8)])
    return root


def test_render_writes_video_with_sound_and_figures(song_dir, tmp_path):
    summary = render("midi:tune#0", "expert", tmp_path / "out", width=160, height=96, max_steps=STEPS,
                     midi_dir=song_dir, progress=False)
    assert not summary["problems"]
    video = probe(tmp_path / "out" / "performance.mp4")
    assert video["frames"] == STEPS and video["video_seconds"] == pytest.approx(STEPS * 0.05)
    assert video["audio_seconds"] == pytest.approx(STEPS * 0.05, abs=0.05)
    data = json.loads((tmp_path / "out" / "performance.json").read_text())
    assert any(n["finger"] is not None for n in data["notes"])  # the expert struck notes...
    assert video["audio_peak"] > 0.05  # ...so the sound is not silence
    for name in ("piano_roll.png", "fingering.png"):
        assert (tmp_path / "out" / name).stat().st_size > 5000


def test_silence_when_nothing_is_pressed(song_dir, tmp_path):
    render("midi:tune#0", "none", tmp_path / "out", width=160, height=96, max_steps=8, midi_dir=song_dir,
           progress=False)
    video = probe(tmp_path / "out" / "performance.mp4")
    assert video["frames"] == 8 and video["audio_peak"] == 0.0


def test_missing_renderer_or_synthesizer_still_writes_the_rest(song_dir, tmp_path, monkeypatch):
    import rp1m_bench.render.audio as audio
    import rp1m_bench.render.performance as performance

    def no_gl(*args, **kwargs):
        raise performance.RendererMissing("MuJoCo could not render offscreen: install EGL (Debian: libegl1)")

    monkeypatch.setattr(performance, "make_renderer", no_gl)
    summary = render("midi:tune#0", "expert", tmp_path / "a", max_steps=6, midi_dir=song_dir, progress=False)
    assert "install EGL" in summary["problems"][0] and "video" not in summary["files"]
    assert (tmp_path / "a" / "piano_roll.png").exists() and (tmp_path / "a" / "fingering.png").exists()
    monkeypatch.undo()

    def no_synth(*args, **kwargs):
        raise audio.SynthesizerMissing("no synthesizer; install FluidSynth (Debian: libfluidsynth3)")

    monkeypatch.setattr(audio, "synthesize", no_synth)
    summary = render("midi:tune#0", "expert", tmp_path / "b", width=160, height=96, max_steps=6,
                     midi_dir=song_dir, progress=False)
    assert "libfluidsynth3" in summary["problems"][0]
    video = probe(tmp_path / "b" / "performance.mp4")
    assert video["frames"] == 6 and video["audio_seconds"] == 0.0


def test_figures_from_python(song_dir):
    perf = record("midi:tune#0", "expert", frames=False, max_steps=STEPS, midi_dir=song_dir, progress=False)
    assert perf.pressed.shape == (STEPS, 88) and not perf.frames
    notes = struck_notes(perf)
    assert notes and all(n["finger"] is None or 0 <= n["finger"] < 10 for n in notes)
    for fig in (piano_roll(perf), fingering_figure(perf)):
        assert fig.axes and fig.axes[0].get_title()
    # a recorded performance is the evaluator's episode: same seed, same presses, same F1
    from rp1m_bench.evaluation.evaluator import evaluate_song

    full = record("midi:tune#0", "expert", frames=False, midi_dir=song_dir, progress=False)
    assert full.metrics["f1"] == evaluate_song("expert", "midi:tune#0", midi_dir=song_dir).metrics["f1"]
    np.testing.assert_array_equal(full.pressed[:STEPS], perf.pressed)
