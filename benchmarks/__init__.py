"""Benchmarks of rayviz: export frame rates, ray casting against real engines."""
