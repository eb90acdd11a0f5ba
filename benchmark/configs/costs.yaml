# Measured by `bench perf --whole-run --save-costs` (last: hopper, 100,000 env steps per online run, quick's evaluation protocol; offline methods at quick's budget), one thread.
# Read by benchmark/costs.py: `bench list` and `bench run --dry-run` price runs from it.
machine: Intel(R) Xeon(R) Processor, 2 cores, Linux, torch 2.13.0+cpu, 1 thread
core_s_per_100k_env_steps:
  gail: 99.9
  dida: 98.3
  sail: 119.8
  gwil: 125.0
  tpil: 105.3
  ppo: 69.9
  gwil-sac: 1431.2
offline_core_s_per_1k_updates:
  bc: 2.32
