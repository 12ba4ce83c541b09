"""Benchmark studies: ``python -m studies.benchmarks.<name>`` from the repository root."""
