"""Training imitation policies on the RP1M dataset, and acting with them."""

from rp1m_bench.train.loop import TrainResult, TrainSettings, train

__all__ = ["TrainResult", "TrainSettings", "train"]
