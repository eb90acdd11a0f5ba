"""Benchmark harness for imitation learning from noisy demonstrations (DIDA, ICML 2024)."""
