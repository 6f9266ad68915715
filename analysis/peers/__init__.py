"""Peer codes run on the paper's cases for comparison (optional extra ``peers``).

* ``pysph_plate``  the 2D plate (SPEC section 4) in PySPH, serial, with the Brookshaw
  operator and forward Euler; skipped with a clear message where PySPH is absent.
"""
