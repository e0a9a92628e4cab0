"""rp1m-bench: the RP1M bimanual robot piano dataset and imitation-learning benchmark."""

__version__ = "0.1.0"
