# bumpsim workflow: full reproduction of the experiments of Wang et al., Granular Matter 21(2),
# 2019 (SPEC §6). `snakemake -j2` builds everything switched on below into results/.
# Keys, types and ranges: workflow/schemas/config.schema.yaml (unknown keys are errors);
# a commented list of every key: config/README.md. A run's scene is the default scene
# (bumpsim/schemas/scene.schema.yaml: the paper's validation set-up) plus the overrides below.

# --- what `rule all` builds ----------------------------------------------------------------
experiments:
  validation: true       # Fig. 7
  damping: true          # Fig. 8
  energy_loss: true      # Fig. 9
  energy_budget: true    # Fig. 10
  gap_sweep: true        # Figs. 12-14 (44 runs)
  mixed: true            # Figs. 16-19 (250 surfaces per gap reading)
  conventions: true      # SPEC §2: S_stop vs beta for the dashpot conventions
  clumps: auto           # Figs. 21-23; auto = on when clumps.scenes matches scene files
  friction: true         # issue 13: Coulomb friction and rolling (SPEC §9.2, docs/friction.md)
  work_precision: true   # SPEC §7: error vs wall time of the solvers (bench/work_precision.py, ~20 s)
  incline: true          # SPEC §9 / issue 12: slopes, regimes, friction law, phase diagram
recordings: auto         # rerun .rrd per trajectory case; auto = on when `bumpsim record` exists
compile: auto            # first jobs: `bumpsim compile` of the kernels, two parts on the two cores
                         # (auto = on when the installed bumpsim has it)
comparison: true         # results/paper_comparison.md + .csv (needs the experiments it reads)
benchmarks: true         # results/benchmarks.csv from every job's benchmark TSV

# Scene keys (dotted, as `bumpsim run --set`) applied to every run of every experiment,
# e.g. {solver.dt_safety: 0.005} for a finer DEM time step (default 0.01).
scene: {}

# Sweep experiments whose DEM runs end as soon as their rest trough is decided, at the trough's
# static equilibrium (solver.end: trapped; docs/performance.md §4b: on every run of these three,
# the same status and rest trough as the run to rest, |dS_stop| <= 1.4e-6 m, 46-63 % fewer
# steps); [] runs every one to rest.
end_trapped: [gap_sweep, mixed, conventions]

# At most this many jobs (one process each) share the batches of a sweep experiment: a batch
# process costs ~0.3-0.5 s before its first step, a job uses one core; with the job order of
# common.smk (PRIORITY) fewer, longer jobs pack the two cores as well (bench/job_plan.py,
# docs/workflow.md "Jobs", "Job order"). Raise them on a cluster.
jobs:
  gap_sweep: 1           # 4 batches (one per r-bar), 44 runs
  conventions: 1         # 6 batches (DEM and event per v0)
  mixed: 2               # the 10 chunks of `mixed.chunk` samples
  incline: 2             # 7 batches (vbar, independence, level, trapping, phase per v0, random)

# --- experiments -------------------------------------------------------------------------------
validation:              # Fig. 7: uniform touching 0.05 m discs, DEM vs the exact rigid model
  v0: [0.3, 0.5, 1.0]    # initial velocities (m/s)
  damping: 0.5           # beta
  methods: [dem, event]  # event = exact event-driven rigid model (SPEC §3); paper = its algorithm
  scene: {}              # extra scene overrides for this experiment only

damping:                 # Fig. 8: two damping ratios, full run and the first 3 discs
  v0: 0.5
  damping: [0.1, 0.9]
  methods: [dem, event]
  scene: {}

energy_loss:             # Fig. 9: dE at the primary collision (collision_dE) and per disc (eq. 39)
  v0: 0.5
  damping: [0.1, 0.2, 0.3, 0.4, 0.5, 0.9]
  scene: {}

energy_budget:           # Fig. 10: E_k, E_s, U, E_beta, E_t vs S
  v0: 1.0
  damping: 0.9
  scene: {}

gap_sweep:               # Figs. 12-14: uniform rows r-bar x eta (a Paramspace table)
  radius: [0.04, 0.05, 0.06, 0.07]
  gap_ratio: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
  v0: 1.0
  damping: 0.9
  scene: {}

mixed:                   # Figs. 16-19: seeded random rows (SPEC §4), start on disc 21
  samples: 250           # surfaces per gap reading (sample k = child k of SeedSequence(seed))
  chunk: 50              # samples per batch file (the chunks are dealt to `jobs.mixed` jobs)
  seed: 2019
  v0: 0.5
  damping: 0.9           # the paper does not say; recorded here (SPEC §6)
  start_disc: 21         # first disc from 21 on whose top is on the envelope (next_on_envelope)
  count: 80              # base discs per row: 20 behind the start, 59 ahead (no run leaves it)
  collision_index: 15    # Fig. 18: energy at the 15th primary collision
  # "N(20, 6.5)" read as a gap in mm (absolute) or as a gap coefficient in percent of the mean
  # radius (percent); both are run, the paper table shows which matches the paper's statements
  gap_readings: [absolute, percent]
  gap:
    absolute: {mean: 0.02, sd: 0.0065}   # m
    percent: {mean: 20.0, sd: 6.5}       # % of surface.radius_mean
  radius: {mean: 0.04, sd: 0.01}         # m (N(40, 10) mm)
  scene: {}

conventions:             # SPEC §2: which dashpot convention reproduces the paper
  v0: [0.3, 0.5, 1.0]
  damping: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
  damping_mass: [reduced, body]
  dashpot: [full, no_tension]
  rigid: [kawaguchi, matched]   # restitution of the event solver runs beside the DEM curves
  scene: {}

clumps:                  # Figs. 21-23: one run per scene file (relative to the repository)
  scenes: "config/scenes/clumps/*.yaml"
  scene: {}

friction:                # SPEC §9.2: the validation scene with Coulomb friction (docs/friction.md)
  v0: 0.5                # m/s
  damping: 0.5           # beta (normal dashpot)
  shear_damping: 0.0     # beta_s (shear dashpot, off while sliding); 0 = SPEC §9.2's default
  friction: [0.0, 0.1, 0.3, 0.5]   # mu; 0 = the paper's frictionless model (the disc kernel)
  incline:               # steady descent of a slope: does v-bar depend on mu? (SPEC §9, Dippel)
    slope: 4.0           # degrees (surface.slope); steady at beta 0.5 with damping_mass body
    v0: 0.5
    damping: 0.5
    damping_mass: body   # reduced accelerates on 4 degrees (docs/friction.md)
    friction: [0.0, 0.1, 0.5]      # [] for no incline runs
    count: 400           # base discs (~25 m at v-bar ~ 1.2 m/s in 20 s)
    t_max: 20.0          # s
  scene: {}

recording:               # results/recordings/<case>.rrd, DEM and event of a case together
  experiments: [validation, damping, energy_budget, clumps, friction]
  mixed_samples: [0, 1, 2]   # mixed samples run once more alone (same scene as in the batch)
  fps: 60

work_precision:          # SPEC §7 / issue 7: results/work_precision/, figures/work_precision.png
  dem_dt: [1.0e-4, 3.0e-5, 1.0e-5]            # DEM time steps (s); the dt: auto point is added
  paper_dt: [1.0e-3, 1.0e-4, 1.0e-5]          # time steps of the paper's rigid algorithm (s)
  # converged DEM reference (s); its own error (Richardson, from a run at 2 dt_ref) is written
  # beside the table: ~1e-6 m/s in v_x at 5e-7, 6x below the smallest DEM error above.
  # bench/work_precision.py alone: dt_ref 2.5e-8 and Δt down to 1e-7 (minutes)
  dt_ref: 5.0e-7
  scenes: [validation, mixed]
  # wall time of a point: the median of up to `repeats` timed runs, fewer once they add up to
  # `timed_seconds` (a 0.2 s run is timed once, a 5 ms run 5 times; the bench alone: 3 and 1 s)
  repeats: 5
  timed_seconds: 0.1

incline:                 # SPEC §9 / issue 12: inclined lines (docs/incline.md); DEM unless said
  damping: 0.9           # beta of every incline run
  v0: 0.5                # initial velocity (m/s) of the v-bar(theta) runs, the random rows and
                         # the recordings
  t_max: 30.0            # simulated time per run (s); v-bar is measured on its second half
  row_length: 60.0       # base row ahead of the start (m): surface.count from it per base radius
  methods: [dem, event]  # (a) solvers; event runs with the matched restitution of each convention
  conventions: [reduced, body]   # DEM damping_mass conventions of (a), (c), (d)
  slopes: [0.0, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0]  # (a) theta (deg)
  level_v0: [1.0, 2.0]   # (b) level runs from faster starts: the horizontal law at higher speed
  independence:          # (c) v-bar at steady slopes against beta, convention and v0
    slopes: [1.0, 2.0]
    damping: [0.1, 0.5, 0.9]
    v0: [0.1, 0.5, 2.0]
  trapping:              # (d) distance before rest against theta and v0 below the steady range
    slopes: [0.0, 0.05, 0.1, 0.15]
    v0: [0.1, 0.25, 0.5, 1.0, 2.0]
    scene: {solver.dt_safety: 0.05}   # regimes and rest troughs as at 0.005 (bench/incline_dt.py)
  phase:                 # (e) regime map theta x R/r, each cell from every v0
    size_ratio: [2, 3, 4, 6, 8, 10]   # R/r: body radius / base radius
    body_radius: 0.3     # m; the base radius is body_radius / size_ratio (touching discs)
    slopes: [0.1, 0.3, 1.0, 2.0, 4.0, 8.0, 12.0, 20.0]
    v0: [0.1, 2.0]           # one batch job per v0
    damping_mass: body   # one restitution for every R/r (under reduced it changes with r_j)
    scene: {solver.dt_safety: 0.05}   # regimes as at 0.005, steady v-bar within 0.9 %
  random:                # (f) seeded mixed rows vs the uniform row of the same mean pitch
    samples: 50
    seed: 2026
    slope: 2.0
    damping_mass: body
    start_disc: 21
    radius: {mean: 0.04, sd: 0.0}     # m; sd 0: random spacing only (Dippel 1996)
    gap: {mean: 0.02, sd: 0.0065}     # m
    scene: {solver.dt_safety: 0.07}   # all 51 steady as at 0.005, v-bar within 0.52 %
  recording:             # results/recordings/incline_regimes.rrd: a steady and an accelerating run
    steady: {slope: 1.0, damping_mass: reduced, t_max: 10.0}
    accelerating: {slope: 6.0, damping_mass: reduced, t_max: 10.0}
  # Δt = 0.02 contact periods (vbar, independence, level); trapping, phase and random override
  # it in their `scene:`. Each part's value: the largest of the ladder 0.02, 0.03, 0.05, 0.07 at
  # which (and below) every run keeps its regime, steady v-bar within 1 % and rest trough of the
  # reference at 0.005 (bench/incline_dt.py -> bench/results/incline_dt.md, docs/incline.md)
  scene: {solver.dt_safety: 0.02}
