"""Tests of the evaluation metrics (SPEC §7)."""
