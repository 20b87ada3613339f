"""The FTC benchmark: versioned suites, scoring, reports (docs/benchmark.md)."""
