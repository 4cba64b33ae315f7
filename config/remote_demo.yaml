# The remote in `make demo` (teleop_demo) and bench_stack: these values on top of remote.yaml.
# Girard's dynamic event trigger at the lower loop gains that let the loop hold a command longer
# (a sampled loop with gain g contracts only while g h < 2: docs/trigger.md). 8-9 % of the
# control periods then carry a command, against 21-65 % for the paper's static rule at
# remote.yaml's gains, and the stack needs less CPU. remote.yaml (and the replay references)
# keep the paper's static rule: `teleop_demo --remote-overlay ''` runs it alone.
remote:
  ros__parameters:
    controller:
      budget1: 0.055                         # step-1 loop gain x dt (55 1/s at 1 kHz)
      budget2: 0.165                         # step-2 loop gain x dt (165 1/s)
    trigger:
      kind: dynamic                          # Girard 2015 on top of eq. 10 (docs/trigger.md)
