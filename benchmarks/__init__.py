"""dipe benchmarks (run: python -m benchmarks --help)."""
