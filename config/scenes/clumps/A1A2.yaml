# Paper §4.8, Figs. 21-22: clump A (a disc) on clump-A base discs = the plain validation scene,
# started on the crest of base disc 1 as in §4.3 (the paper places only the other three models
# in a trough). v0 = 0.5 m/s, beta = 0.9.
body: {shape: disc, radius: 0.3, density: 2000.0}
surface: {kind: uniform, radius: 0.05, gap_ratio: 0.0, count: 200}
contact: {law: hertz, damping: 0.9}
start: {disc: 1, vx: 0.5}
