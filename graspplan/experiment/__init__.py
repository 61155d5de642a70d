"""Experiments: YAML configs, the plan pipeline (plan, time, re-check), run outputs and bench sweeps.

>>> result = graspplan.plan("configs/tabletop_barrett.yaml", seed=0)   # PlanResult, timed
"""
