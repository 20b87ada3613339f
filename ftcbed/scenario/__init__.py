"""Scenarios: the strict YAML reader, the schema and the reference."""
