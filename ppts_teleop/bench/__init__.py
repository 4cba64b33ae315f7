"""Benchmarks (`make bench`): speed and CPU figures, printed, never asserted in tests."""
