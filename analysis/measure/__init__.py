"""Measurement: error norms, references at the particles, tables, orders."""
