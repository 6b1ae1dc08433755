"""Benchmark suite of drillstring: baselines (plain Python stepper, regularised solve_ivp model),
kernel profile and the measurements of issue 4. Run ``python benchmarks/run.py [--quick]``."""
