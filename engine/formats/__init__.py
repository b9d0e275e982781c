"""Readers for the phone-sensor exports (used by :mod:`engine.recordings`)."""
