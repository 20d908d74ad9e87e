"""Benchmark harness for offline goal-conditioned hierarchical RL."""

__version__ = "0.1.0"
