"""Random-phase texture synthesis in numpy: the baseline of `microtexture bench --remix`.

The method of microtexture's `remix::random_phase` (Galerne, Gousseau & Morel 2011): per channel
the source (height levelled by its least-squares plane) minus its mean, Hann-tapered over 10 %
of each side at each end, zero-padded to the output's FFT size (the smallest 2-3-5-7-smooth
length >= the output's), scaled to the source's variance; the phase of one white noise's DFT
multiplies every channel's modulus; the inverse FFT, cropped, plus the mean.

Usage: numpy_random_phase.py SOURCE.f64 WIDTH HEIGHT OUT_WIDTH OUT_HEIGHT SEED REPEAT
SOURCE.f64 holds 4 row-major float64 planes (height mm, albedo r, g, b). Prints the best time in
ms and the output height's standard deviation over the source's (should be 1).
"""

import sys
import time

import numpy as np

TAPER_FRACTION = 0.1


def smooth_length(n):
    m = max(n, 1)
    while True:
        r = m
        for p in (2, 3, 5, 7):
            while r % p == 0:
                r //= p
        if r == 1:
            return m
        m += 1


def taper(n):
    ramp = int(round(TAPER_FRACTION * n))
    i = np.arange(n)
    edge = np.minimum(i, n - 1 - i)
    w = np.ones(n)
    inside = edge < ramp
    w[inside] = 0.5 * (1 - np.cos(np.pi * (edge[inside] + 0.5) / ramp))
    return w


def level(z):
    h, w = z.shape
    y, x = np.mgrid[0:h, 0:w]
    a = np.column_stack([np.ones(z.size), x.ravel(), y.ravel()])
    coefficients, *_ = np.linalg.lstsq(a, z.ravel(), rcond=None)
    return z - (a @ coefficients).reshape(z.shape)


def random_phase(planes, out_w, out_h, seed):
    fw, fh = smooth_length(out_w), smooth_length(out_h)
    rng = np.random.default_rng(seed)
    noise = np.fft.rfft2(rng.standard_normal((fh, fw)))
    phase = noise / np.maximum(np.abs(noise), 1e-300)
    out = []
    for c, channel in enumerate(planes):
        if c == 0:
            channel = level(channel)
        sh, sw = min(channel.shape[0], fh), min(channel.shape[1], fw)
        r0, c0 = (channel.shape[0] - sh) // 2, (channel.shape[1] - sw) // 2
        spot = channel[r0:r0 + sh, c0:c0 + sw]
        mean, variance = spot.mean(), spot.var()
        tapered = (spot - mean) * taper(sh)[:, None] * taper(sw)[None, :]
        gain = np.sqrt(variance * fw * fh / max((tapered ** 2).sum(), 1e-300))
        spectrum = np.fft.rfft2(tapered * gain, s=(fh, fw))
        field = np.fft.irfft2(np.abs(spectrum) * phase, s=(fh, fw))
        out.append(field[:out_h, :out_w] + mean)
    return out


def main(argv):
    path, w, h, ow, oh, seed, repeat = argv
    w, h, ow, oh, seed, repeat = map(int, (w, h, ow, oh, seed, repeat))
    planes = np.fromfile(path, dtype="<f8").reshape(4, h, w)
    best = float("inf")
    for _ in range(max(repeat, 1)):
        start = time.perf_counter()
        out = random_phase(planes, ow, oh, seed)
        best = min(best, (time.perf_counter() - start) * 1e3)
    print(f"{best:.1f} {out[0].std() / level(planes[0]).std():.4f}")


if __name__ == "__main__":
    main(sys.argv[1:])
