"""Particles, ghosts, neighbours, kernels and operators: the semi-discrete system."""
