"""Moving particles: the heat equation in the frame of a prescribed flow (``velocity``).

``lagrangian`` advances the particles and their temperatures together; ``disorder``
measures how far the particles they leave are from a lattice.
"""
