"""Peer codes run on the paper's cases for comparison (optional extra ``peers``).

* ``pysph_plate``  the paper's 2D plate (docs/paper-notes.md) in PySPH, serial, with the
  Brookshaw operator and forward Euler; skipped with a clear message where PySPH is absent.
"""
