"""Measuring and comparing coordinate schemes: benchmarks, metrics, reports."""
