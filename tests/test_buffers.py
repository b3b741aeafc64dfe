"""The kernels' output buffers (docs/performance.md §6i.cold): the disc kernel's sample buffer
doubles up to ``dem_disc._DOUBLE_ROWS`` rows, then takes every sample the run can still take at
once, its rows unset (``np.empty``) until written; the rows a run reports are the same
whichever way the buffer grew."""
import numpy as np

import bumpsim
from bumpsim.solvers import dem_disc, driver, kernels, setup


def _samples(t_max):
    scene = bumpsim.load_scene({"contact": {"damping": 0.5}, "start": {"vx": 0.5},
                                "solver": {"t_max": t_max, "output_every": 2e-5}})
    a = driver.disc_arrays(scene)
    out = kernels.run_disc(*driver.disc_kernel_args(scene, a, setup.time_step(scene), scene.x0,
                                                    scene.y0, scene.vx0, scene.vy0))
    samples, n_s = out[0], int(out[1])
    return samples, n_s


def test_grown_sample_buffer_keeps_the_rows():
    short, n_short = _samples(0.5)            # 25 k samples: doubling only
    long, n_long = _samples(2.0)              # 100 k samples: past the doubling, one jump
    assert n_short < dem_disc._DOUBLE_ROWS < n_long
    assert dem_disc._DOUBLE_ROWS < long.shape[0] <= dem_disc._SAMPLE_ROWS
    # the same dynamics and sample grid up to t = 0.5 s (the short run's last row is its end)
    assert short[:n_short - 1].tobytes() == long[:n_short - 1].tobytes()
    t = long[:n_long, 0]
    assert np.all(np.diff(t[:-1]) > 0) and np.isfinite(long[:n_long]).all()
