# Control case (not in the paper): A1A2 started like the clump cases, at rest in trough 5.
body: {shape: disc, radius: 0.3, density: 2000.0}
surface: {kind: uniform, radius: 0.05, gap_ratio: 0.0, count: 200}
contact: {law: hertz, damping: 0.9}
start: {trough: 5, vx: 0.5}
