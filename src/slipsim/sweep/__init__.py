"""Sweeps: many runs from one sweep file."""
