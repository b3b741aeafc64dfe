"""scipy's numbers without scipy: the three results the paper table (:mod:`.comparison`) needs,
transcribed from scipy 1.17's algorithms, the same operations in the same order, so the values
are bit for bit scipy's (``tests/test_compare_stats.py`` checks them against scipy): a
Spearman rank correlation (``scipy.stats.spearmanr``), a count of peaks
(``scipy.signal.find_peaks`` with ``distance`` and ``prominence``) and a one-sample two-sided KS
p-value against a uniform law (``scipy.stats.kstest``, exact mode). Importing scipy.signal and
scipy.stats costs ~0.9 s CPU, more than the rest of the ``bumpsim compare`` process (issue 11).
Only the KS p-value's branches of small p (statistic >= 0.5; n x^2 > 4 for n <= 140, >= 2.2
above) call ``scipy.special.smirnov`` (~0.2 s import); the workflow's table takes none of
them."""
from __future__ import annotations

import math

import numpy as np

def _rank_average(a: np.ndarray) -> np.ndarray:
    """``scipy.stats.rankdata(a)`` (method 'average') of a 1-D array without NaNs."""
    a = np.asarray(a)
    i = np.argsort(a, kind="stable")
    y = a[i]
    start = np.concatenate(([True], y[:-1] != y[1:]))
    first = np.flatnonzero(start)               # 0-based first position of each tie group
    count = np.diff(first, append=len(y))
    avg = first + (count + 1) / 2.0             # ranks first+1 .. first+count: their mean
    ranks = np.empty(len(y), dtype=np.float64)
    ranks[i] = np.repeat(avg, count)
    return ranks


def spearman_rho(a, b) -> float:
    """``scipy.stats.spearmanr(a, b).statistic`` of two 1-D arrays without NaNs."""
    a, b = np.asarray(a), np.asarray(b)
    if len(a) <= 1 or (a[0] == a).all() or (b[0] == b).all():
        return np.nan
    ranked = np.column_stack((_rank_average(a), _rank_average(b)))
    return float(np.corrcoef(ranked, rowvar=0)[1, 0])


def count_peaks(x, distance: float, prominence: float) -> int:
    """``len(scipy.signal.find_peaks(x, distance=distance, prominence=prominence)[0])``."""
    x = np.asarray(x, dtype=np.float64)
    xs = x.tolist()
    # _local_maxima_1d: a plateau's peak is its middle sample
    peaks = []
    i, i_max = 1, len(xs) - 1
    while i < i_max:
        if xs[i - 1] < xs[i]:
            i_ahead = i + 1
            while i_ahead < i_max and xs[i_ahead] == xs[i]:
                i_ahead += 1
            if xs[i_ahead] < xs[i]:
                peaks.append((i + i_ahead - 1) // 2)
                i = i_ahead
        i += 1
    # _select_by_peak_distance: the highest peaks first (numpy's default argsort, as scipy)
    peaks_a = np.array(peaks, dtype=np.intp)
    dist = math.ceil(distance)
    keep = [True] * len(peaks)
    for j in np.argsort(x[peaks_a])[::-1].tolist():
        if not keep[j]:
            continue
        k = j - 1
        while 0 <= k and peaks[j] - peaks[k] < dist:
            keep[k] = False
            k -= 1
        k = j + 1
        while k < len(peaks) and peaks[k] - peaks[j] < dist:
            keep[k] = False
            k += 1
    # _peak_prominences (no window), then prominence >= the minimum
    n = 0
    for p in (p for p, kp in zip(peaks, keep) if kp):
        top = xs[p]
        i, left_min = p, top
        while 0 <= i and xs[i] <= top:
            if xs[i] < left_min:
                left_min = xs[i]
            i -= 1
        i, right_min = p, top
        while i <= i_max and xs[i] <= top:
            if xs[i] < right_min:
                right_min = xs[i]
            i += 1
        if prominence <= top - max(left_min, right_min):
            n += 1
    return n


_E128 = 128
_EP128 = np.ldexp(np.longdouble(1), _E128)
_EM128 = np.ldexp(np.longdouble(1), -_E128)
_SQRT2PI = np.sqrt(2 * np.pi)
_LOG_2PI = np.log(2 * np.pi)
_MIN_LOG = -708
_SQRT3 = np.sqrt(3)
_PI_SQUARED = np.pi ** 2
_PI_FOUR = np.pi ** 4
_PI_SIX = np.pi ** 6
_STIRLING_COEFFS = [-2.955065359477124183e-2, 6.4102564102564102564e-3,
                    -1.9175269175269175269e-3, 8.4175084175084175084e-4,
                    -5.952380952380952381e-4, 7.9365079365079365079e-4,
                    -2.7777777777777777778e-3, 8.3333333333333333333e-2]


def _ks_clip(p):
    return np.clip(p, 0.0, 1.0)


def _ks_select(cdfprob, sfprob, cdf):
    return _ks_clip(np.where(cdf, cdfprob, sfprob))


def _ks_smirnov(n, x):
    from scipy.special import smirnov  # the rare branches only (~0.2 s import)

    return smirnov(n, x)


def _ks_dmtw(n, d, cdf=True):
    """scipy.stats._ksstats._kolmogn_DMTW (Durbin matrix, Marsaglia-Tsang-Wang)."""
    if d >= 1.0:
        return _ks_select(1.0, 0.0, cdf)
    nd = n * d
    if nd <= 0.5:
        return _ks_select(0.0, 1.0, cdf)
    k = int(np.ceil(nd))
    h = k - nd
    m = 2 * k - 1
    H = np.zeros([m, m])
    intm = np.arange(1, m + 1)
    v = 1.0 - h ** intm
    w = np.empty(m)
    fac = 1.0
    for j in intm:
        w[j - 1] = fac
        fac /= j
        v[j - 1] *= fac
    tt = max(2 * h - 1.0, 0)**m - 2*h**m
    v[-1] = (1.0 + tt) * fac
    for i in range(1, m):
        H[i - 1:, i] = w[:m - i + 1]
    H[:, 0] = v
    H[-1, :] = np.flip(v, axis=0)
    Hpwr = np.eye(np.shape(H)[0])
    nn = n
    expnt = 0
    Hexpnt = 0
    while nn > 0:
        if nn % 2:
            Hpwr = np.matmul(Hpwr, H)
            expnt += Hexpnt
        H = np.matmul(H, H)
        Hexpnt *= 2
        if np.abs(H[k - 1, k - 1]) > _EP128:
            H /= _EP128
            Hexpnt += _E128
        nn = nn // 2
    p = Hpwr[k - 1, k - 1]
    for i in range(1, n + 1):
        p = i * p / n
        if np.abs(p) < _EM128:
            p *= _EP128
            expnt -= _E128
    if expnt != 0:
        p = np.ldexp(p, expnt)
    return _ks_select(p, 1.0-p, cdf)


def _ks_pomeranz_j1j2(i, n, ll, ceilf, roundf):
    if i == 0:
        j1, j2 = -ll - ceilf - 1, ll + ceilf - 1
    else:
        ip1div2, ip1mod2 = divmod(i + 1, 2)
        if ip1mod2 == 0:
            if ip1div2 == n + 1:
                j1, j2 = n - ll - ceilf - 1, n + ll + ceilf - 1
            else:
                j1, j2 = ip1div2 - 1 - ll - roundf - 1, ip1div2 + ll - 1 + ceilf - 1
        else:
            j1, j2 = ip1div2 - 1 - ll - 1, ip1div2 + ll + roundf - 1
    return max(j1 + 2, 0), min(j2, n)


def _ks_pomeranz(n, x, cdf=True):
    """scipy.stats._ksstats._kolmogn_Pomeranz."""
    t = n * x
    ll = int(np.floor(t))
    f = 1.0 * (t - ll)
    g = min(f, 1.0 - f)
    ceilf = (1 if f > 0 else 0)
    roundf = (1 if f > 0.5 else 0)
    npwrs = 2 * (ll + 1)
    gpower = np.empty(npwrs)
    twogpower = np.empty(npwrs)
    onem2gpower = np.empty(npwrs)
    gpower[0] = 1.0
    twogpower[0] = 1.0
    onem2gpower[0] = 1.0
    expnt = 0
    g_over_n, two_g_over_n, one_minus_two_g_over_n = g/n, 2*g/n, (1 - 2*g)/n
    for m in range(1, npwrs):
        gpower[m] = gpower[m - 1] * g_over_n / m
        twogpower[m] = twogpower[m - 1] * two_g_over_n / m
        onem2gpower[m] = onem2gpower[m - 1] * one_minus_two_g_over_n / m
    V0 = np.zeros([npwrs])
    V1 = np.zeros([npwrs])
    V1[0] = 1
    V0s, V1s = 0, 0
    j1, j2 = _ks_pomeranz_j1j2(0, n, ll, ceilf, roundf)
    for i in range(1, 2 * n + 2):
        k1 = j1
        V0, V1 = V1, V0
        V0s, V1s = V1s, V0s
        V1.fill(0.0)
        j1, j2 = _ks_pomeranz_j1j2(i, n, ll, ceilf, roundf)
        if i == 1 or i == 2 * n + 1:
            pwrs = gpower
        else:
            pwrs = (twogpower if i % 2 else onem2gpower)
        ln2 = j2 - k1 + 1
        if ln2 > 0:
            conv = np.convolve(V0[k1 - V0s:k1 - V0s + ln2], pwrs[:ln2])
            conv_start = j1 - k1
            conv_len = j2 - j1 + 1
            V1[:conv_len] = conv[conv_start:conv_start + conv_len]
            if 0 < np.max(V1) < _EM128:
                V1 *= _EP128
                expnt -= _E128
            V1s = V0s + j1 - k1
    ans = V1[n - V1s]
    for m in range(1, n + 1):
        if np.abs(ans) > _EP128:
            ans *= _EM128
            expnt += _E128
        ans *= m
    if expnt != 0:
        ans = np.ldexp(ans, expnt)
    return _ks_select(ans, 1.0 - ans, cdf)


def _ks_pelz_good(n, x, cdf=True):
    """scipy.stats._ksstats._kolmogn_PelzGood."""
    if x <= 0.0:
        return _ks_select(0.0, 1.0, cdf)
    if x >= 1.0:
        return _ks_select(1.0, 0.0, cdf)
    z = np.sqrt(n) * x
    zsquared, zthree, zfour, zsix = z**2, z**3, z**4, z**6
    qlog = -_PI_SQUARED / 8 / zsquared
    if qlog < _MIN_LOG:
        return _ks_select(0.0, 1.0, cdf)
    q = np.exp(qlog)
    k1a = -zsquared
    k1b = _PI_SQUARED / 4
    k2a = 6 * zsix + 2 * zfour
    k2b = (2 * zfour - 5 * zsquared) * _PI_SQUARED / 4
    k2c = _PI_FOUR * (1 - 2 * zsquared) / 16
    k3d = _PI_SIX * (5 - 30 * zsquared) / 64
    k3c = _PI_FOUR * (-60 * zsquared + 212 * zfour) / 16
    k3b = _PI_SQUARED * (135 * zfour - 96 * zsix) / 4
    k3a = -30 * zsix - 90 * z**8
    K0to3 = np.zeros(4)
    maxk = int(np.ceil(16 * z / np.pi))
    for k in range(maxk, 0, -1):
        m = 2 * k - 1
        msquared, mfour, msix = m**2, m**4, m**6
        qpower = np.power(q, 8 * k)
        coeffs = np.array([1.0,
                           k1a + k1b*msquared,
                           k2a + k2b*msquared + k2c*mfour,
                           k3a + k3b*msquared + k3c*mfour + k3d*msix])
        K0to3 *= qpower
        K0to3 += coeffs
    K0to3 *= q
    K0to3 *= _SQRT2PI
    K0to3 /= np.array([z, 6 * zfour, 72 * z**7, 6480 * z**10])
    q = np.exp(-_PI_SQUARED / 2 / zsquared)
    ks = np.arange(maxk, 0, -1)
    ksquared = ks ** 2
    sqrt3z = _SQRT3 * z
    kspi = np.pi * ks
    qpwers = q ** ksquared
    k2extra = np.sum(ksquared * qpwers)
    k2extra *= _PI_SQUARED * _SQRT2PI/(-36 * zthree)
    K0to3[2] += k2extra
    k3extra = np.sum((sqrt3z + kspi) * (sqrt3z - kspi) * ksquared * qpwers)
    k3extra *= _PI_SQUARED * _SQRT2PI/(216 * zsix)
    K0to3[3] += k3extra
    powers_of_n = np.power(n * 1.0, np.arange(len(K0to3)) / 2.0)
    K0to3 /= powers_of_n
    if not cdf:
        K0to3 *= -1
        K0to3[0] += 1
    return sum(K0to3)


def _log_nfactorial_div_n_pow_n(n):
    rn = 1.0/n
    return np.log(n)/2 - n + _LOG_2PI/2 + rn * np.polyval(_STIRLING_COEFFS, rn/n)


def _kolmogn_sf(n: int, x):
    """scipy.stats._ksstats._kolmogn(n, x, cdf=False): Pr(D_n > x)."""
    cdf = False
    if x >= 1.0:
        return _ks_select(1.0, 0.0, cdf)
    if x <= 0.0:
        return _ks_select(0.0, 1.0, cdf)
    t = n * x
    if t <= 1.0:
        if t <= 0.5:
            return _ks_select(0.0, 1.0, cdf)
        if n <= 140:
            prob = np.prod(np.arange(1, n+1) * (1.0/n) * (2*t - 1))
        else:
            prob = np.exp(_log_nfactorial_div_n_pow_n(n) + n * np.log(2*t-1))
        return _ks_select(prob, 1.0 - prob, cdf)
    if t >= n - 1:
        prob = 2 * (1.0 - x)**n
        return _ks_select(1 - prob, prob, cdf)
    if x >= 0.5:
        prob = 2 * _ks_smirnov(n, x)
        return _ks_select(1.0 - prob, prob, cdf)
    nxsquared = t * x
    if n <= 140:
        if nxsquared <= 0.754693:
            prob = _ks_dmtw(n, x, cdf=True)
            return _ks_select(prob, 1.0 - prob, cdf)
        if nxsquared <= 4:
            prob = _ks_pomeranz(n, x, cdf=True)
            return _ks_select(prob, 1.0 - prob, cdf)
        prob = 2 * _ks_smirnov(n, x)
        return _ks_select(1.0 - prob, prob, cdf)
    if nxsquared >= 370.0:
        return 0.0
    if nxsquared >= 2.2:
        prob = 2 * _ks_smirnov(n, x)
        return _ks_clip(prob)
    if nxsquared >= 18.0:
        cdfprob = 1.0
    elif n <= 100000 and n * x**1.5 <= 1.4:
        cdfprob = _ks_dmtw(n, x, cdf=True)
    else:
        cdfprob = _ks_pelz_good(n, x, cdf=True)
    return _ks_select(cdfprob, 1.0 - cdfprob, cdf)


def ks_uniform_pvalue(sample, loc: float, scale: float) -> float:
    """``scipy.stats.kstest(sample, "uniform", args=(loc, scale)).pvalue`` (two-sided, exact
    mode) of a 1-D sample without NaNs."""
    x = np.sort(np.asarray(sample, dtype=np.float64))
    n = x.shape[-1]
    z = np.asarray((x - np.asarray(loc)) / np.asarray(scale), dtype=np.float64)
    cdfvals = np.zeros(z.shape, dtype=np.float64)        # uniform.cdf: 0 below, z in (0, 1),
    cdfvals[z >= 1.0] = 1.0                             # 1 from the upper end on
    inside = (0.0 < z) & (z < 1.0)
    cdfvals[inside] = z[inside]
    dplus = (np.arange(1.0, n + 1, dtype=np.float64) / n - cdfvals).max()
    dminus = (cdfvals - np.arange(0.0, n, dtype=np.float64) / n).max()
    d = np.asarray(dplus if dplus > dminus else dminus)
    # kstwo.sf(d, n): 1 at or below its support's lower end 0.5/n, 0 from 1 on
    if d <= 0.5 / n:
        prob = 1.0
    elif d >= 1.0:
        prob = 0.0
    else:
        prob = _kolmogn_sf(int(n), d[()])
    return float(np.clip(np.asarray(prob, dtype=np.float64), 0.0, 1.0))
