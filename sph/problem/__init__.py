"""The problem layer: what a run spec says (no numba, no scipy at import)."""
