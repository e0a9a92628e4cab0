"""Experts that play songs: the training-free planned expert (and, later, DroQ specialists)."""

from rp1m_bench.experts.planned import PlannedExpert

__all__ = ["PlannedExpert"]
