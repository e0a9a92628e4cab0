"""MP4 with sound, written with PyAV (FFmpeg's libraries, shipped in its wheel): H.264 video, AAC audio."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np


def write_mp4(path: Path, frames: list[np.ndarray], fps: int, audio: np.ndarray | None = None,
              sample_rate: int = 44_100) -> Path:
    """Writes frames (H, W, 3 uint8) at `fps` and, when given, mono int16 `audio`, to `path`."""
    import av

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    height, width = frames[0].shape[:2]
    with av.open(str(path), mode="w") as container:
        video = container.add_stream("libx264", rate=fps)
        video.width, video.height = width - width % 2, height - height % 2
        video.pix_fmt = "yuv420p"
        video.options = {"crf": "23", "preset": "veryfast"}
        sound = None
        if audio is not None:
            sound = container.add_stream("aac", rate=sample_rate)
            sound.layout = "mono"
        for frame in frames:
            image = av.VideoFrame.from_ndarray(np.ascontiguousarray(frame[: video.height, : video.width]), format="rgb24")
            container.mux(video.encode(image))
        container.mux(video.encode())
        if sound is not None:
            chunk = 1024
            for start in range(0, len(audio), chunk):
                block = audio[start:start + chunk].astype(np.int16)[None]
                piece = av.AudioFrame.from_ndarray(block, format="s16", layout="mono")
                piece.sample_rate = sample_rate
                piece.pts = start
                piece.time_base = Fraction(1, sample_rate)
                container.mux(sound.encode(piece))
            container.mux(sound.encode())
    return path


def probe(path: Path) -> dict:
    """Returns what an MP4 holds: frame count, video duration, audio duration and peak amplitude."""
    import av

    out = {"frames": 0, "video_seconds": 0.0, "audio_seconds": 0.0, "audio_peak": 0.0}
    with av.open(str(path)) as container:
        stream = container.streams.video[0]
        for frame in container.decode(stream):
            out["frames"] += 1
        out["video_seconds"] = float(stream.frames / stream.average_rate) if stream.average_rate else 0.0
    with av.open(str(path)) as container:
        if container.streams.audio:
            samples, rate = 0, container.streams.audio[0].rate
            for frame in container.decode(audio=0):
                block = frame.to_ndarray()
                samples += frame.samples
                out["audio_peak"] = max(out["audio_peak"], float(np.abs(block).max()))
            out["audio_seconds"] = samples / rate
    return out
