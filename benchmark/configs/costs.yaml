# Measured by `bench perf --whole-run --save-costs` (last: hopper, 100,000 env steps per online run, quick's evaluation protocol; offline methods at quick's budget), one thread.
# Read by benchmark/costs.py: `bench list` and `bench run --dry-run` price runs from it.
machine: Intel(R) Xeon(R) Processor, 2 cores, Linux, torch 2.13.0+cpu, 1 thread
core_s_per_100k_env_steps:
  gail: 37.8
  dida: 66.1
  sail: 44.4
  gwil: 51.9
  tpil: 69.2
  ppo: 33.7
  gwil-sac: 1431.2
offline_core_s_per_1k_updates:
  bc: 1.43
