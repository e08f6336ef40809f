"""What C(Theta_c, theta) would be if the probe and the grains turned independently.

The paper's covariance of two angles over a run,
    C(x, y) = 1 - <(x' - y')^2> / (<x'^2> + <y'^2>),   x' = x - <x>,
is the product of two factors:
    C = rho * B,   rho = <x'y'> / (s_x s_y),   B = 2 s_x s_y / (s_x^2 + s_y^2) = 2 r / (1 + r^2),
rho the correlation of the two paths and B <= 1 a bound set only by the ratio r = s_x / s_y of
their spreads. C is small whenever one angle wanders much further than the other, whatever the
coupling.

rho of two independent diffusing angles is not small either: the correlation of two independent
random walks over one run is as broad as -1 ... 1 (Yule's nonsense correlation), and since
Brownian paths are self-similar its spread does not shrink with the run's length.

The null test: surrogate pairs that keep each angle's increments' power spectrum (hence its
msd) and the size of its net drift, but draw the Fourier phases and the drift's sign of the two
independently (phase-randomized surrogates, Theiler et al., Physica D 58, 77 (1992)). p is the
fraction of surrogate pairs whose C reaches the observed one. The same surrogates give the null
of the correlation of the two angles' increments over a lag, which, unlike C, narrows as the
run grows.
"""
import numpy as np


def covariance(x, y):
    """the paper's C(x, y) over the whole series; rows of 2-d arrays are series"""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    x = x - x.mean(axis=-1, keepdims=True)
    y = y - y.mean(axis=-1, keepdims=True)
    return 1.0 - np.mean((x - y) ** 2, axis=-1) / (np.mean(x * x, axis=-1) + np.mean(y * y, axis=-1))


def amplitude_bound(x, y):
    """B = 2 s_x s_y / (s_x^2 + s_y^2): the largest C two paths of these spreads can have"""
    sx, sy = np.std(x), np.std(y)
    return 2.0 * sx * sy / (sx * sx + sy * sy)


def path_correlation(x, y):
    """rho: the Pearson correlation of the two paths, C / B"""
    return float(np.corrcoef(x, y)[0, 1])


def surrogates(x, count, rng):
    """count paths (rows) whose increments have the power spectrum of x's and a net drift of
    x's size, with random Fourier phases and a random drift sign"""
    d = np.diff(np.asarray(x, float))
    drift = d.mean()
    amplitude = np.abs(np.fft.rfft(d - drift))
    phase = rng.uniform(0.0, 2.0 * np.pi, (count, amplitude.size))
    phase[:, 0] = 0.0
    if d.size % 2 == 0:
        phase[:, -1] = 0.0  # the Nyquist term of a real series is real
    steps = np.fft.irfft(amplitude * np.exp(1j * phase), n=d.size, axis=1)
    steps += drift * rng.choice((-1.0, 1.0), (count, 1))
    return np.concatenate([np.zeros((count, 1)), np.cumsum(steps, axis=1)], axis=1)


def increments_correlation(x, y, lag):
    """the correlation of x(t + lag) - x(t) and y(t + lag) - y(t), lag in samples; rows of 2-d
    arrays are series"""
    dx = x[..., lag:] - x[..., :-lag]
    dy = y[..., lag:] - y[..., :-lag]
    dx = dx - dx.mean(axis=-1, keepdims=True)
    dy = dy - dy.mean(axis=-1, keepdims=True)
    return np.sum(dx * dy, axis=-1) / np.sqrt(np.sum(dx * dx, axis=-1) * np.sum(dy * dy, axis=-1))


def null_test(x, y, count=2000, seed=1, lags=()):
    """C, B, rho and the surrogate null of C for two angle series sampled at the same times:
    its 5 and 95 % quantiles and p = P(C_null >= C); for each lag (in samples) the increments'
    correlation and the 95 % quantile of its null"""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 16:
        raise ValueError(f"null_test: {x.size} finite samples, need at least 16")
    rng = np.random.default_rng(seed)
    c = float(covariance(x, y))
    sx, sy = surrogates(x, count, rng), surrogates(y, count, rng)
    null = covariance(sx, sy)
    out = {"C": c, "B": float(amplitude_bound(x, y)), "rho": path_correlation(x, y),
           "p": float((np.sum(null >= c) + 1) / (count + 1)),
           "q05": float(np.quantile(null, 0.05)), "q95": float(np.quantile(null, 0.95))}
    for lag in lags:
        out[f"incr_{lag}"] = float(increments_correlation(x, y, lag))
        out[f"incr_{lag}_q95"] = float(np.quantile(increments_correlation(sx, sy, lag), 0.95))
    return out
