"""Training: imitation policies on the RP1M dataset (`loop`), DAgger with the training-free expert
(`dagger`), and OT-DroQ specialists (`specialist`)."""

from rp1m_bench.train.dagger import DaggerSettings, run_dagger
from rp1m_bench.train.loop import TrainResult, TrainSettings, train

__all__ = ["DaggerSettings", "TrainResult", "TrainSettings", "run_dagger", "train"]
