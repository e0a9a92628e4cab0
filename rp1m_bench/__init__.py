"""rp1m-bench: the RP1M bimanual robot piano dataset and imitation-learning benchmark."""

__version__ = "0.1.0"


def _register_gymnasium() -> None:
    # Registered lazily by entry-point string, so importing rp1m_bench stays light.
    try:
        import gymnasium
    except ImportError:  # gymnasium is a dependency; tolerate its absence in odd installs
        return
    if "rp1m/Piano-v0" not in gymnasium.registry:
        gymnasium.register(id="rp1m/Piano-v0", entry_point="rp1m_bench.env.gym_env:PianoGymEnv")


_register_gymnasium()
