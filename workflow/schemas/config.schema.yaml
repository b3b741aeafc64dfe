# JSON schema of the workflow configuration (config/config.yaml, config/ci.yaml).
# validate() in workflow/rules/common.smk checks it and fills the defaults below.
$schema: "https://json-schema.org/draft/2020-12/schema"
title: bumpsim workflow configuration
type: object
additionalProperties: false

definitions:
  switch: {oneOf: [{type: boolean}, {const: auto}]}
  overrides:
    description: "scene keys in dotted form (as bumpsim run --set) -> value"
    type: object
    default: {}
    propertyNames: {pattern: "^[a-z_]+(\\.[a-z_]+)+$"}
    additionalProperties: {type: [number, string, boolean, integer]}
  speed: {type: number, exclusiveMinimum: 0}
  dts: {type: array, minItems: 1, uniqueItems: true, items: {type: number, exclusiveMinimum: 0}}
  beta: {type: number, minimum: 0, exclusiveMaximum: 1}
  betas: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/beta"}}
  slopes:
    type: array
    minItems: 1
    uniqueItems: true
    items: {type: number, exclusiveMinimum: -90, exclusiveMaximum: 90}
  slope: {type: number, exclusiveMinimum: -90, exclusiveMaximum: 90}
  damping_mass: {enum: [reduced, body]}
  incline_run:
    type: object
    additionalProperties: false
    required: [slope, damping_mass, t_max]
    properties:
      slope: {$ref: "#/definitions/slope"}
      damping_mass: {$ref: "#/definitions/damping_mass"}
      t_max: {type: number, exclusiveMinimum: 0}
  methods:
    type: array
    minItems: 1
    uniqueItems: true
    items: {enum: [dem, event, paper]}

properties:
  cli:
    type: string
    description: "command that runs the bumpsim CLI (default: bumpsim on PATH, else next to the Python running snakemake)"
  python:
    type: string
    description: "Python that runs bench/work_precision.py (default: the Python running snakemake; with --sdm conda: python)"
  experiments:
    type: object
    additionalProperties: false
    default: {}
    properties:
      validation: {type: boolean, default: true}
      damping: {type: boolean, default: true}
      energy_loss: {type: boolean, default: true}
      energy_budget: {type: boolean, default: true}
      gap_sweep: {type: boolean, default: true}
      mixed: {type: boolean, default: true}
      conventions: {type: boolean, default: true}
      clumps: {$ref: "#/definitions/switch", default: auto}
      friction: {type: boolean, default: true}
      work_precision: {type: boolean, default: true}
      incline: {type: boolean, default: true}
  recordings: {$ref: "#/definitions/switch", default: auto}
  compile: {$ref: "#/definitions/switch", default: auto, description: "first jobs compile the numba kernels (bumpsim compile), two parts on two cores; auto = when the installed bumpsim has it"}
  comparison: {type: boolean, default: true}
  benchmarks: {type: boolean, default: true}
  scene: {$ref: "#/definitions/overrides", default: {}}
  end_trapped:
    description: "sweep experiments whose DEM runs end as soon as the rest trough is decided (solver.end: trapped, docs/performance.md §4b); [] = every run to rest"
    type: array
    uniqueItems: true
    items: {enum: [gap_sweep, mixed, conventions]}
    default: [gap_sweep, mixed, conventions]
  jobs:
    description: "at most this many jobs (processes) share the batches of a sweep experiment; fewer jobs, less start-up, but one core per job (docs/workflow.md)"
    type: object
    additionalProperties: false
    default: {}
    properties:
      gap_sweep: {type: integer, minimum: 1, default: 1}
      conventions: {type: integer, minimum: 1, default: 1}
      mixed: {type: integer, minimum: 1, default: 2}
      incline: {type: integer, minimum: 1, default: 2}

  validation:
    type: object
    additionalProperties: false
    default: {}
    properties:
      v0: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/speed"}, default: [0.3, 0.5, 1.0]}
      damping: {$ref: "#/definitions/beta", default: 0.5}
      methods: {$ref: "#/definitions/methods", default: [dem, event]}
      scene: {$ref: "#/definitions/overrides", default: {}}
  damping:
    type: object
    additionalProperties: false
    default: {}
    properties:
      v0: {$ref: "#/definitions/speed", default: 0.5}
      damping: {$ref: "#/definitions/betas", default: [0.1, 0.9]}
      methods: {$ref: "#/definitions/methods", default: [dem, event]}
      scene: {$ref: "#/definitions/overrides", default: {}}
  energy_loss:
    type: object
    additionalProperties: false
    default: {}
    properties:
      v0: {$ref: "#/definitions/speed", default: 0.5}
      damping: {$ref: "#/definitions/betas", default: [0.1, 0.2, 0.3, 0.4, 0.5, 0.9]}
      scene: {$ref: "#/definitions/overrides", default: {}}
  energy_budget:
    type: object
    additionalProperties: false
    default: {}
    properties:
      v0: {$ref: "#/definitions/speed", default: 1.0}
      damping: {$ref: "#/definitions/beta", default: 0.9}
      scene: {$ref: "#/definitions/overrides", default: {}}
  gap_sweep:
    type: object
    additionalProperties: false
    default: {}
    properties:
      radius: {type: array, minItems: 1, uniqueItems: true, items: {type: number, exclusiveMinimum: 0}, default: [0.04, 0.05, 0.06, 0.07]}
      gap_ratio: {type: array, minItems: 1, uniqueItems: true, items: {type: number, minimum: 0}, default: [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]}
      v0: {$ref: "#/definitions/speed", default: 1.0}
      damping: {$ref: "#/definitions/beta", default: 0.9}
      scene: {$ref: "#/definitions/overrides", default: {}}
  mixed:
    type: object
    additionalProperties: false
    default: {}
    properties:
      samples: {type: integer, minimum: 1, default: 250}
      chunk: {type: integer, minimum: 1, default: 50}
      seed: {type: integer, minimum: 0, default: 2019}
      v0: {$ref: "#/definitions/speed", default: 0.5}
      damping: {$ref: "#/definitions/beta", default: 0.9}
      start_disc: {type: integer, minimum: 1, default: 21}
      count: {type: integer, minimum: 3, default: 80}
      collision_index: {type: integer, minimum: 1, default: 15}
      gap_readings:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [absolute, percent]}
        default: [absolute, percent]
      gap:
        type: object
        additionalProperties: false
        default: {}
        properties:
          absolute:
            type: object
            additionalProperties: false
            default: {}
            properties:
              mean: {type: number, minimum: 0, default: 0.02}
              sd: {type: number, minimum: 0, default: 0.0065}
          percent:
            type: object
            additionalProperties: false
            default: {}
            properties:
              mean: {type: number, minimum: 0, default: 20.0}
              sd: {type: number, minimum: 0, default: 6.5}
      radius:
        type: object
        additionalProperties: false
        default: {}
        properties:
          mean: {type: number, exclusiveMinimum: 0, default: 0.04}
          sd: {type: number, minimum: 0, default: 0.01}
      scene: {$ref: "#/definitions/overrides", default: {}}
  conventions:
    type: object
    additionalProperties: false
    default: {}
    properties:
      v0: {type: array, minItems: 1, uniqueItems: true, items: {$ref: "#/definitions/speed"}, default: [0.3, 0.5, 1.0]}
      damping: {$ref: "#/definitions/betas", default: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]}
      damping_mass: {type: array, minItems: 1, uniqueItems: true, items: {enum: [reduced, body]}, default: [reduced, body]}
      dashpot: {type: array, minItems: 1, uniqueItems: true, items: {enum: [full, no_tension]}, default: [full, no_tension]}
      rigid: {type: array, uniqueItems: true, items: {enum: [kawaguchi, matched]}, default: [kawaguchi, matched]}
      scene: {$ref: "#/definitions/overrides", default: {}}
  clumps:
    type: object
    additionalProperties: false
    default: {}
    properties:
      scenes:
        description: "glob(s) of clump scene files, relative to the repository (the Snakefile's folder)"
        default: "config/scenes/clumps/*.yaml"
        oneOf:
          - {type: string, minLength: 1}
          - {type: array, minItems: 1, items: {type: string, minLength: 1}}
      scene: {$ref: "#/definitions/overrides", default: {}}
  friction:
    type: object
    additionalProperties: false
    default: {}
    properties:
      v0: {type: number, default: 0.5}
      damping: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.5}
      shear_damping: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.0}
      friction:
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, minimum: 0}
        default: [0.0, 0.1, 0.3, 0.5]
      incline:
        type: object
        additionalProperties: false
        default: {}
        properties:
          slope: {type: number, exclusiveMinimum: -90, exclusiveMaximum: 90, default: 4.0}
          v0: {type: number, default: 0.5}
          damping: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.5}
          damping_mass: {enum: [reduced, body], default: body}
          friction:
            type: array
            uniqueItems: true
            items: {type: number, minimum: 0}
            default: [0.0, 0.1, 0.5]
          count: {type: integer, minimum: 2, default: 400}
          t_max: {type: number, exclusiveMinimum: 0, default: 20.0}
      scene: {$ref: "#/definitions/overrides", default: {}}
  recording:
    type: object
    additionalProperties: false
    default: {}
    properties:
      experiments:
        type: array
        uniqueItems: true
        items: {enum: [validation, damping, energy_loss, energy_budget, gap_sweep, clumps,
                       friction]}
        default: [validation, damping, energy_budget, clumps, friction]
      mixed_samples:
        description: "mixed samples recorded (both gap readings in one recording), each < mixed.samples"
        type: array
        uniqueItems: true
        items: {type: integer, minimum: 0}
        default: [0, 1, 2]
      fps: {type: number, minimum: 0, default: 60}
  work_precision:
    type: object
    additionalProperties: false
    default: {}
    properties:
      dem_dt: {$ref: "#/definitions/dts", default: [1.0e-4, 1.0e-5, 1.0e-6]}
      paper_dt: {$ref: "#/definitions/dts", default: [1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6]}
      dt_ref: {type: number, exclusiveMinimum: 0, default: 5.0e-7}
      scenes:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [validation, mixed]}
        default: [validation, mixed]
      repeats: {type: integer, minimum: 1, default: 5, description: "time each point up to this many times (the median) ..."}
      timed_seconds: {type: number, minimum: 0, default: 0.1, description: "... stopping once its timed runs add up to this many seconds (bench/work_precision.py --repeats, --timed-seconds)"}
  incline:
    type: object
    additionalProperties: false
    default: {}
    description: "SPEC §9 / issue 12: inclined lines (docs/incline.md)"
    properties:
      damping: {$ref: "#/definitions/beta", default: 0.9}
      v0: {type: number, default: 0.5}
      t_max: {type: number, exclusiveMinimum: 0, default: 30.0}
      row_length: {type: number, exclusiveMinimum: 0, default: 60.0}
      methods:
        type: array
        minItems: 1
        uniqueItems: true
        items: {enum: [dem, event]}
        default: [dem, event]
      conventions:
        type: array
        minItems: 1
        uniqueItems: true
        items: {$ref: "#/definitions/damping_mass"}
        default: [reduced, body]
      slopes: {$ref: "#/definitions/slopes", default: [0.0, 0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0]}
      level_v0: {type: array, minItems: 1, uniqueItems: true, items: {type: number}, default: [1.0, 2.0]}
      independence:
        type: object
        additionalProperties: false
        default: {}
        properties:
          slopes: {$ref: "#/definitions/slopes", default: [1.0, 2.0]}
          damping: {$ref: "#/definitions/betas", default: [0.1, 0.5, 0.9]}
          v0: {type: array, minItems: 1, uniqueItems: true, items: {type: number}, default: [0.1, 0.5, 2.0]}
          scene: {$ref: "#/definitions/overrides", default: {}}
      trapping:
        type: object
        additionalProperties: false
        default: {}
        properties:
          slopes: {$ref: "#/definitions/slopes", default: [0.0, 0.05, 0.1, 0.15]}
          v0: {type: array, minItems: 1, uniqueItems: true, items: {type: number}, default: [0.1, 0.25, 0.5, 1.0, 2.0]}
          scene: {$ref: "#/definitions/overrides", default: {}}
      phase:
        type: object
        additionalProperties: false
        default: {}
        properties:
          size_ratio: {type: array, minItems: 1, uniqueItems: true, items: {type: number, exclusiveMinimum: 0}, default: [2, 3, 4, 6, 8, 10]}
          body_radius: {type: number, exclusiveMinimum: 0, default: 0.3}
          slopes: {$ref: "#/definitions/slopes", default: [0.1, 0.3, 1.0, 2.0, 4.0, 8.0, 12.0, 20.0]}
          v0: {type: array, minItems: 1, uniqueItems: true, items: {type: number}, default: [0.1, 2.0]}
          damping_mass: {$ref: "#/definitions/damping_mass", default: body}
          scene: {$ref: "#/definitions/overrides", default: {}}
      random:
        type: object
        additionalProperties: false
        default: {}
        properties:
          samples: {type: integer, minimum: 1, default: 50}
          seed: {type: integer, minimum: 0, default: 2026}
          slope: {$ref: "#/definitions/slope", default: 2.0}
          damping_mass: {$ref: "#/definitions/damping_mass", default: body}
          start_disc: {type: integer, minimum: 1, default: 21}
          radius:
            type: object
            additionalProperties: false
            default: {}
            properties:
              mean: {type: number, exclusiveMinimum: 0, default: 0.04}
              sd: {type: number, minimum: 0, default: 0.0}
          gap:
            type: object
            additionalProperties: false
            default: {}
            properties:
              mean: {type: number, minimum: 0, default: 0.02}
              sd: {type: number, minimum: 0, default: 0.0065}
          scene: {$ref: "#/definitions/overrides", default: {}}
      recording:
        type: object
        additionalProperties: false
        default: {}
        properties:
          steady: {$ref: "#/definitions/incline_run", default: {slope: 1.0, damping_mass: reduced, t_max: 10.0}}
          accelerating: {$ref: "#/definitions/incline_run", default: {slope: 6.0, damping_mass: reduced, t_max: 10.0}}
      scene: {$ref: "#/definitions/overrides", default: {}}
