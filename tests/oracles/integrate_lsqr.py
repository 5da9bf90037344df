#!/usr/bin/env python3
"""Normal integration by sparse least squares: an oracle independent of the library's design.

The library integrates by a Poisson equation solved with the discrete cosine transform. This
script writes the gradient equations themselves and solves them as one sparse least-squares
problem (scipy.sparse, the normal equations by a sparse direct solve; the "least squares"
formulation of Queau, Durou & Aujol, "Normal integration: a survey", JMIV 2018):

    z[r, c+1] - z[r, c] = d * (p[r, c] + p[r, c+1]) / 2      for every horizontal pair
    z[r-1, c] - z[r, c] = d * (q[r, c] + q[r-1, c]) / 2      for every vertical pair

with p = -n_x / n_z and q = -n_y / n_z (x along the columns, y up, so row r-1 lies above row
r), d the pixel size, and one more equation fixing the constant; the mean height is then 0.

Usage: integrate_lsqr.py NORMALS.f32 WIDTH HEIGHT PIXEL_MM OUT.f64
NORMALS.f32: WIDTH*HEIGHT*3 little-endian float32 (x, y, z per pixel, rows top first).
OUT.f64: WIDTH*HEIGHT little-endian float64 heights in mm, rows top first.
"""
import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def integrate(normals, pixel_mm):
    h, w, _ = normals.shape
    nz = np.maximum(normals[..., 2].astype(np.float64), 1e-3)
    p = -normals[..., 0] / nz
    q = -normals[..., 1] / nz
    index = np.arange(h * w).reshape(h, w)
    rows, cols, vals, rhs = [], [], [], []
    eq = 0
    # Horizontal pairs.
    a, b = index[:, :-1].ravel(), index[:, 1:].ravel()
    n = a.size
    rows += [np.arange(eq, eq + n)] * 2
    cols += [b, a]
    vals += [np.ones(n), -np.ones(n)]
    rhs.append(pixel_mm * (p[:, :-1] + p[:, 1:]).ravel() / 2)
    eq += n
    # Vertical pairs: from row r to row r-1 (up).
    lower, upper = index[1:, :].ravel(), index[:-1, :].ravel()
    n = lower.size
    rows += [np.arange(eq, eq + n)] * 2
    cols += [upper, lower]
    vals += [np.ones(n), -np.ones(n)]
    rhs.append(pixel_mm * (q[1:, :] + q[:-1, :]).ravel() / 2)
    eq += n
    # The constant: the first pixel's height (a row of all pixels would make A^T A dense); the
    # mean is removed afterwards.
    rows.append(np.array([eq]))
    cols.append(np.array([0]))
    vals.append(np.array([1.0]))
    rhs.append(np.zeros(1))
    eq += 1
    A = sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(eq, h * w)
    )
    b = np.concatenate(rhs)
    z = spla.spsolve((A.T @ A).tocsc(), A.T @ b)
    return (z - z.mean()).reshape(h, w)


def main():
    path, w, h, pixel_mm, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), sys.argv[5]
    normals = np.fromfile(path, dtype="<f4").reshape(h, w, 3)
    integrate(normals, pixel_mm).astype("<f8").tofile(out)


if __name__ == "__main__":
    main()
