"""Datasets from play: demonstrator self-play (generate), DAgger rounds (dagger), statistics
(stats)."""
