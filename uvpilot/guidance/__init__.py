"""Paths, line-of-sight guidance laws, lookahead laws and waypoint switching."""
