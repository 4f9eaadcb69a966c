"""Baselines the paper compares DAF with: GC-PlaNet (see :mod:`daf.baselines.gc_planet`)."""
