"""The baselines the paper compares DAF with: GC-PlaNet (its reward objective,
:mod:`daf.baselines.gc_planet`, and its return planner, :mod:`daf.baselines.returns`) and the
plan skeleton with random parameters (:mod:`daf.baselines.plan_skeleton`)."""
