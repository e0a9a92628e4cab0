"""rp1m-bench: the RP1M bimanual robot piano dataset and imitation-learning benchmark."""

import warnings

__version__ = "0.1.0"

# Headless machines: robopianist's imports probe a display (glfw) and ffmpeg (pydub) that the
# simulation never uses; their warnings would only bury real messages.
warnings.filterwarnings("ignore", message=".*DISPLAY environment variable is missing")
warnings.filterwarnings("ignore", message="Couldn't find ffmpeg or avconv")


def _quiet_fluidsynth() -> None:
    # pyfluidsynth prints "'fluidsynth' was found at ..." to *stdout* on import whenever $CI is set,
    # which would corrupt `--json` output. Import it once here with stdout sent to stderr.
    import contextlib
    import sys

    with contextlib.redirect_stdout(sys.stderr):
        try:
            import fluidsynth  # noqa: F401
        except Exception:  # audio is optional for simulation; robopianist reports it when used
            pass


_quiet_fluidsynth()


def _register_gymnasium() -> None:
    # Registered lazily by entry-point string, so importing rp1m_bench stays light.
    try:
        import gymnasium
    except ImportError:  # gymnasium is a dependency; tolerate its absence in odd installs
        return
    if "rp1m/Piano-v0" not in gymnasium.registry:
        gymnasium.register(id="rp1m/Piano-v0", entry_point="rp1m_bench.env.gym_env:PianoGymEnv")


_register_gymnasium()
