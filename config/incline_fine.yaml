# The full incline maps (SPEC §9, issue 12.3; docs/incline.md), merged over config.yaml:
#   snakemake -j2 incline --configfile config/incline_fine.yaml
# Finer slope ladders, 60 s runs, the 60 x 8 x 2 phase diagram (the same map as
# bench/incline_phase.py, which runs it against the clock), four independence slopes.
incline:
  t_max: 60.0
  row_length: 130.0
  slopes: [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5,
           4.0, 4.5, 5.0, 5.5, 6.0, 7.0, 8.0, 9.0, 10.0]
  independence: {slopes: [0.5, 1.0, 2.0, 3.0], damping: [0.1, 0.5, 0.9], v0: [0.1, 0.5, 2.0]}
  trapping:
    slopes: [0.0, 0.025, 0.05, 0.075, 0.1, 0.125, 0.15, 0.175]
    v0: [0.05, 0.1, 0.25, 0.5, 1.0, 2.0]
  phase:
    size_ratio: [2, 3, 4, 5, 6, 7, 8, 10]
    slopes: [0.1, 0.109, 0.12, 0.131, 0.143, 0.157, 0.171, 0.188, 0.205, 0.224, 0.245, 0.269, 0.294, 0.321, 0.352, 0.385, 0.421, 0.46, 0.504, 0.551, 0.603, 0.659, 0.721, 0.789, 0.863, 0.944, 1.03, 1.13, 1.24, 1.35, 1.48, 1.62, 1.77, 1.94, 2.12, 2.32, 2.54, 2.77, 3.03, 3.32, 3.63, 3.97, 4.35, 4.75, 5.2, 5.69, 6.22, 6.81, 7.45, 8.15, 8.91, 9.75, 10.7, 11.7, 12.8, 14.0, 15.3, 16.7, 18.3, 20.0]
    v0: [0.1, 2.0]
  random: {samples: 50}
