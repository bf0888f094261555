"""Thin service shells around ``shared/``: settings, bus wiring and loops."""
