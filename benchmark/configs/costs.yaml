# Measured by `bench perf --whole-run --save-costs` (last: hopper, 100,000 env steps per online run, quick's evaluation protocol; offline methods at quick's budget), one thread.
# Read by benchmark/costs.py: `bench list` and `bench run --dry-run` price runs from it.
machine: Intel(R) Xeon(R) Processor, 2 cores, Linux, torch 2.13.0+cpu, 1 thread
core_s_per_100k_env_steps:
  gail: 42.2
  dida: 99.4
  sail: 54.2
  gwil: 61.4
  tpil: 101.0
  ppo: 42.6
  gwil-sac: 1431.2
offline_core_s_per_1k_updates:
  bc: 1.44
