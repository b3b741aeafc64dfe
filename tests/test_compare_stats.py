"""bumpsim.experiments.scipy_port, the compare table's transcriptions of scipy's Spearman rho,
find_peaks count and KS p-value (the compare process imports no scipy.stats or scipy.signal),
gives scipy's numbers bit for bit."""
import math

import numpy as np
import pytest

from bumpsim.experiments import scipy_port as cmp

scipy_stats = pytest.importorskip("scipy.stats")
scipy_signal = pytest.importorskip("scipy.signal")


def _same(a, b):
    return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1, a) == math.copysign(1, b))


@pytest.mark.parametrize("seed", range(40))
def test_spearman_bitwise(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 400))
    a = rng.normal(size=n)
    b = a * rng.uniform(-1, 1) + rng.normal(size=n)
    if seed % 3 == 0:  # ties
        a, b = np.round(a, 1), np.round(b, 1)
    if seed % 5 == 0:
        b = np.full(n, 2.0)  # constant: nan
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        want = float(scipy_stats.spearmanr(a, b).statistic)
    assert _same(cmp.spearman_rho(a, b), want)


def test_rank_average_ties():
    a = np.array([3.0, 1.0, 3.0, 2.0, 3.0, -0.0, 0.0])
    assert cmp._rank_average(a).tolist() == scipy_stats.rankdata(a).tolist()


@pytest.mark.parametrize("seed", range(40))
def test_count_peaks_matches_find_peaks(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(0, 3000))
    x = np.cumsum(rng.normal(size=n)) + 3 * np.sin(np.arange(n) / rng.uniform(2, 30))
    if seed % 2:  # plateaus and ties
        x = np.round(x, 0)
    for distance in (1, 3, 10, 10.5):
        for prom in (0.0, 0.01, 0.5, 2.0):
            want = len(scipy_signal.find_peaks(x, distance=distance, prominence=prom)[0])
            assert cmp.count_peaks(x, distance=distance, prominence=prom) == want


def _ks_cases():
    rng = np.random.default_rng(7)
    for n in (5, 6, 10, 20, 50, 100, 140, 141, 200, 300, 500, 1200):
        for kind in range(6):
            if kind == 0:
                x = rng.uniform(0, 0.9, n)
            elif kind == 1:
                x = rng.uniform(0, 0.6, n)          # too few near 0.9: small p
            elif kind == 2:
                x = rng.beta(2, 2, n) * 0.9
            elif kind == 3:
                x = (np.arange(n) + 0.5) / n * 0.9  # almost exact: p ~ 1
            elif kind == 4:
                x = rng.uniform(0, 1.0, n)          # some above the upper end (cdf 1)
            else:
                x = np.round(rng.uniform(-0.05, 0.95, n), 2)  # ties, some below 0
            yield n, kind, x


@pytest.mark.parametrize("n,kind,x", list(_ks_cases()))
def test_ks_uniform_pvalue_bitwise(n, kind, x):
    want = float(scipy_stats.kstest(x, "uniform", args=(0.0, 0.9)).pvalue)
    assert _same(cmp.ks_uniform_pvalue(x, 0.0, 0.9), want)


@pytest.mark.parametrize("n", [5, 8, 30, 100, 140, 141, 400, 2000])
def test_kolmogn_sf_all_branches(n):
    """Every branch of _kolmogn against scipy's kstwo.sf, on a grid of statistics."""
    for d in np.concatenate((np.linspace(0.0, 1.0, 201), [0.5 / n, 1.0 / n, (n - 1.0) / n])):
        want = float(np.clip(scipy_stats.kstwo.sf(d, n), 0.0, 1.0))
        if d <= 0.5 / n:
            got = 1.0
        elif d >= 1.0:
            got = 0.0
        else:
            got = float(cmp._kolmogn_sf(n, np.float64(d)))
        assert _same(got, want), (n, d)


def test_compare_imports_no_scipy_stats_or_signal(tmp_path):
    import subprocess
    import sys
    code = ("import sys; import bumpsim.experiments.comparison as c0; import bumpsim.experiments.scipy_port as c; import numpy as np;"
            "c.spearman_rho(np.arange(5.), np.arange(5.)[::-1]);"
            "c.count_peaks(np.sin(np.arange(200) / 5), 10, 0.01);"
            "c.ks_uniform_pvalue(np.linspace(0.01, 0.89, 50), 0.0, 0.9);"
            "print(sorted(m for m in sys.modules if m.startswith(('scipy.stats', 'scipy.signal'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
