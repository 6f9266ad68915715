"""Benchmarks and the peer comparison."""
