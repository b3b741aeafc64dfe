# JSON schema of a bumpsim scene file (SPEC §8.1). Every key has a default: the paper's
# validation scene (§3): a 0.3 m disc on touching 0.05 m discs, Hertz, G = 100 GPa, v0 = 0.5.
$schema: "https://json-schema.org/draft/2020-12/schema"
title: bumpsim scene
type: object
additionalProperties: false
default: {}
properties:
  body:
    type: object
    additionalProperties: false
    default: {}
    properties:
      shape: {enum: [disc, clump], default: disc, description: "moving body: a single disc, or a clump of discs (§4.8, docs/clumps.md)"}
      radius: {type: number, exclusiveMinimum: 0, default: 0.3, description: "disc radius r (m); for a clump its area-equivalent radius"}
      density: {type: number, exclusiveMinimum: 0, default: 2000.0, description: "kg/m^3 (unit thickness)"}
      # shape: clump only (no schema default: filled when the body is a clump)
      clump: {enum: [A, B, C, ring], description: "Fig. 20: A one disc, B 8 / C 16 touching sub-discs on the primary's perimeter, ring: sub_discs of them (default A)"}
      sub_discs: {type: integer, minimum: 3, description: "number of sub-discs of a ring clump (B: 8, C: 16)"}
      phase: {type: number, description: "polar angle (deg) of the first sub-disc centre at theta = 0 (default 90: one on top)"}
      sub_radius: {type: number, description: "sub-disc radius as a fraction of the touching radius R sin(pi/n), in (0, 1] (default 1: neighbours touch)"}
      rotation: {enum: [free, restricted], description: "free: integrate the rotation; restricted: omega = 0 (Figs. 21-22) (default free)"}
  surface:
    type: object
    additionalProperties: false
    default: {}
    properties:
      kind: {enum: [uniform, mixed, explicit], default: uniform}
      slope: {type: number, exclusiveMinimum: -90, exclusiveMaximum: 90, default: 0, description: "inclination θ of the line of base centres (degrees, SPEC §9.1): gravity g (sin θ, −cos θ) in the line frame; positive drives the body towards +x"}
      density: {type: number, exclusiveMinimum: 0, default: 2000.0, description: "base disc density (kg/m^3): nominal mass for damping_mass reduced"}
      count: {type: integer, minimum: 2, default: 200, description: "number of base discs (uniform, mixed)"}
      # uniform
      radius: {type: number, exclusiveMinimum: 0, default: 0.05, description: "r̄ (m)"}
      gap_ratio: {type: number, minimum: 0, default: 0.0, description: "η: gap = η r̄"}
      # mixed
      radius_mean: {type: number, exclusiveMinimum: 0, default: 0.04}
      radius_sd: {type: number, minimum: 0, default: 0.01}
      radius_min: {type: number, exclusiveMinimum: 0, default: 0.005, description: "radii <= this are redrawn"}
      gap_mean: {type: number, minimum: 0, default: 0.02}
      gap_sd: {type: number, minimum: 0, default: 0.0065}
      gap_reading: {enum: [absolute, percent], default: absolute}
      seed: {type: integer, minimum: 0, default: 0}
      sample: {type: integer, minimum: 0, default: 0}
      # explicit
      radii: {type: array, minItems: 2, items: {type: number, exclusiveMinimum: 0}}
      gaps:
        oneOf:
          - {type: number, minimum: 0}
          - {type: array, items: {type: number, minimum: 0}}
      file: {type: string, minLength: 1, description: "CSV with columns radius,gap (m)"}
      # base clumps (no schema default: A = plain discs); each base disc is replaced by a clump of
      # the same area at the same centre
      clump: {enum: [A, B, C, ring], description: "clump type of every base disc (default A: discs)"}
      sub_discs: {type: integer, minimum: 3, description: "sub-discs of a ring base clump"}
      phase: {type: number, description: "polar angle (deg) of the first sub-disc of each base clump (default 90: one on top)"}
      sub_radius: {type: number, description: "sub-disc radius of each base clump as a fraction of the touching radius, in (0, 1] (default 1)"}
  contact:
    type: object
    additionalProperties: false
    default: {}
    properties:
      law: {enum: [hertz, linear], default: hertz}
      shear_modulus: {type: number, exclusiveMinimum: 0, default: 1.0e+11, description: "G (Pa), Hertz"}
      poisson: {type: number, minimum: 0, exclusiveMaximum: 0.5, default: 0.3}
      stiffness: {type: number, exclusiveMinimum: 0, default: 1.0e+8, description: "k_n (N/m), linear"}
      damping: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.5, description: "critical damping ratio β"}
      dashpot: {enum: [full, no_tension], default: full}
      dashpot_stiffness: {enum: [tangent, secant], default: tangent}
      damping_mass: {enum: [reduced, body], default: reduced}
      # Coulomb friction and rolling (SPEC §9.2, docs/friction.md); 0 = the paper's frictionless model
      friction: {type: number, minimum: 0, default: 0.0, description: "Coulomb friction coefficient μ (limit on the elastic normal force); > 0 runs the rotating-body kernel, the body spins"}
      shear_damping: {type: number, minimum: 0, exclusiveMaximum: 1, default: 0.0, description: "critical damping ratio β_s of the shear dashpot (off while sliding); used only with friction > 0"}
  start:
    type: object
    additionalProperties: false
    default: {}
    properties:
      disc: {type: integer, minimum: 1, default: 1, description: "1-based base disc the body starts on top of"}
      disc_policy: {enum: [exact, next_on_envelope], default: exact}
      vx: {type: number, default: 0.5, description: "initial horizontal velocity v0 (m/s)"}
      trough: {type: integer, minimum: 1, description: "start at rest in the trough between base discs k and k+1 (exclusive with disc); no default"}
      omega: {type: number, description: "initial angular velocity (rad/s, anticlockwise positive); only where the rotation is integrated (friction > 0, or a free clump); no default"}
      settle: {type: boolean, description: "trough start: let the body settle at rest (beta 0.9) before v0 is applied (default true)"}
  solver:
    type: object
    additionalProperties: false
    default: {}
    properties:
      method: {enum: [dem, event, paper], default: dem}
      dt:
        default: auto
        oneOf:
          - {const: auto}
          - {type: number, exclusiveMinimum: 0}
      dt_safety: {type: number, exclusiveMinimum: 0, maximum: 1, default: 0.01, description: "auto dt = dt_safety x contact period (0.01 = 100 steps per period: the largest value meeting the accuracy rule of docs/performance.md)"}
      paper_dt: {type: number, exclusiveMinimum: 0, default: 1.0e-4, description: "Δt of the paper's algorithm (s)"}
      t_max: {type: number, exclusiveMinimum: 0, default: 60.0}
      output_every: {type: number, exclusiveMinimum: 0, default: 1.0e-3}
      restitution: {enum: [kawaguchi, matched], default: kawaguchi}
      rest_speed: {type: number, exclusiveMinimum: 0, default: 1.0e-4}
      rest_time: {type: number, exclusiveMinimum: 0, default: 0.02}
      end: {enum: [rest, trapped], description: "rest (default): integrate until the rest test holds; trapped: end as soon as the body can never leave its trough, at that trough's static equilibrium (frictionless disc on a level row only; docs/performance.md §4b); no schema default"}
  gravity: {type: number, minimum: 0, default: 9.81}
