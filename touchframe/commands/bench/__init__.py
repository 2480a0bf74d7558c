"""Benchmarks behind ``touchframe bench ...``: medians, sizes, and a same-run baseline."""
