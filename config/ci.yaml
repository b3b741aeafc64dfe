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
  chunk: 3               # 4 batches (2 per gap reading) ...
jobs: {mixed: 2, incline: 2, conventions: 1}   # ... dealt to 2 jobs; 7 incline batches to 2
conventions:
  v0: [0.5]
  damping: [0.1, 0.9]
  rigid: [kawaguchi]
clumps:
  scenes: [config/scenes/clumps/A1A2.yaml, config/scenes/clumps/C1B2_restricted.yaml]
friction:
  friction: [0.0, 0.5]
  incline: {friction: [0.0, 0.5], count: 200, t_max: 10.0}
recording:
  experiments: [validation, friction]
  mixed_samples: [1]
work_precision:
  dem_dt: [1.0e-4, 1.0e-5]
  paper_dt: [1.0e-3, 1.0e-4]
  dt_ref: 2.5e-6
  scenes: [validation]
incline:
  t_max: 10.0
  row_length: 20.0
  slopes: [0.0, 1.0, 8.0]
  level_v0: [2.0]
  independence: {slopes: [1.0], damping: [0.9], v0: [0.1, 2.0]}
  trapping: {slopes: [0.05], v0: [0.1, 0.5]}
  phase: {size_ratio: [3, 6], slopes: [0.3, 2.0, 12.0], v0: [0.1, 2.0]}
  random: {samples: 3}
  recording:
    steady: {slope: 1.0, damping_mass: reduced, t_max: 2.0}
    accelerating: {slope: 6.0, damping_mass: reduced, t_max: 2.0}
