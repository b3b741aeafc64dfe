# Small, fast configuration for CI and smoke tests (tests/test_workflow.py): every experiment
# and every output kind of the full reproduction, on a few cases each. Merged over
# config/config.yaml: `snakemake -j2 --configfile config/ci.yaml`.
validation:
  v0: [0.5]
damping:
  damping: [0.1, 0.9]
  methods: [dem]
energy_loss:
  damping: [0.1, 0.9]
gap_sweep:
  radius: [0.04, 0.07]
  gap_ratio: [0.0, 1.0]
mixed:
  samples: 6
  chunk: 3
conventions:
  v0: [0.5]
  damping: [0.1, 0.9]
  rigid: [kawaguchi]
clumps:
  scenes: [config/scenes/clumps/A1A2.yaml, config/scenes/clumps/C1B2_restricted.yaml]
recording:
  experiments: [validation]
  mixed_samples: [1]
work_precision:
  dem_dt: [1.0e-4, 1.0e-5]
  paper_dt: [1.0e-3, 1.0e-4]
  dt_ref: 2.5e-6
  scenes: [validation]
