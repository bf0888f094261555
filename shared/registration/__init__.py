"""Planar registration of robots maps (issue 15)."""
