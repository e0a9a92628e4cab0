"""The sound of a performance: the keys actually pressed, through robopianist's FluidSynth synthesizer."""

from __future__ import annotations

import numpy as np

from rp1m_bench.errors import Rp1mError

SAMPLE_RATE = 44_100


class SynthesizerMissing(Rp1mError):
    """No FluidSynth library for the synthesizer."""


def midi_messages(pressed: np.ndarray, sustain: np.ndarray, dt: float) -> list:
    """Returns robopianist MIDI messages (note on/off, sustain) for key activations per step."""
    from robopianist.music import midi_message
    from robopianist.music.midi_file import key_number_to_midi_number

    events = []
    previous, pedal = np.zeros(88, bool), False
    for t, (keys, down) in enumerate(zip(pressed, sustain)):
        time = (t + 1) * dt  # a step's keys sound at its end, when the physics has moved them
        for key in np.flatnonzero(keys & ~previous):
            events.append(midi_message.NoteOn(note=key_number_to_midi_number(key), velocity=100, time=time))
        for key in np.flatnonzero(previous & ~keys):
            events.append(midi_message.NoteOff(note=key_number_to_midi_number(key), time=time))
        if down and not pedal:
            events.append(midi_message.SustainOn(time=time))
        if pedal and not down:
            events.append(midi_message.SustainOff(time=time))
        previous, pedal = keys, bool(down)
    return events


def synthesize(pressed: np.ndarray, sustain: np.ndarray, dt: float, duration: float,
               sample_rate: int = SAMPLE_RATE) -> np.ndarray:
    """Returns mono int16 samples of exactly `duration` seconds: silence when nothing was pressed."""
    total = int(round(duration * sample_rate))
    events = [e for e in midi_messages(pressed, sustain, dt)]
    if not any(type(e).__name__ == "NoteOn" for e in events):
        return np.zeros(total, np.int16)  # sustain-only input makes FluidSynth hiss
    try:
        from robopianist.music.synthesizer import Synthesizer
    except (ImportError, OSError) as exc:
        raise SynthesizerMissing(
            f"no synthesizer ({exc}); install FluidSynth (Debian: libfluidsynth3) for the sound"
        ) from None
    synth = Synthesizer(sample_rate=sample_rate)
    try:
        samples = np.asarray(synth.get_samples(events))
    finally:
        synth.stop()
    # robopianist's waveform starts at time 0 and runs a second past the last event; cut to the video
    audio = np.zeros(total, np.int16)
    audio[: min(total, len(samples))] = samples[:total]
    return audio
