# Paper §4.8 (Figs. 20-23): moving clump C on base discs that are all clump B, rotation restricted.
# Started at rest in trough 5 (between base clumps 5 and 6, body lowered vertically until its
# first contact, then settled), then v0 = 0.5 m/s; beta = 0.9.
body: {shape: clump, clump: C, radius: 0.3, density: 2000.0, rotation: restricted}
surface: {kind: uniform, radius: 0.05, gap_ratio: 0.0, count: 200, clump: B}
contact: {law: hertz, damping: 0.9}
start: {trough: 5, vx: 0.5}
