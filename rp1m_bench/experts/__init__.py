"""Experts that play songs: the training-free planned expert (`planned`) and the OT-DroQ
specialists' agent (`droq`)."""

from rp1m_bench.experts.planned import PlannedExpert

__all__ = ["PlannedExpert"]
