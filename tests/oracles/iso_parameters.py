"""surfalize's ISO 25178 parameters of a topography with non-measured points, the oracle of
tests/formats.rs' analysis test.

Usage: iso_parameters.py RAW.f64 FILLED.f64 WIDTH HEIGHT DX_UM DY_UM -> prints JSON.

RAW.f64: the heights in µm as read from the instrument file (row 0 first, NaN where not
measured), little-endian float64. FILLED.f64: the same field after the F-operator (the
least-squares plane of the measured points) with its non-measured points filled, as the library
fills them. surfalize refuses every parameter of a surface with non-measured points ("must be
filled before any other operation"), so:

- "height": Sa, Sq, Sp, Sv, Sz, Ssk, Sku over the measured points only: the non-measured ones
  masked (surfalize's mask excludes points from the levelling fit and the height statistics),
  then level() (least-squares plane of the unmasked points).
- "areal": Sdq, Sdr, Sal of FILLED as given (already levelled: not levelled again).
- "own_fill": Sdq, Sdr, Sal after surfalize's own fill_nonmeasured ('nearest', its default)
  and level(), to show what the choice of fill does; not compared. (Its 'linear' fill, scipy's
  griddata over a Delaunay triangulation of every measured point, takes minutes on these
  files and is left out.)
"""
import json
import sys
import warnings

import numpy as np
from surfalize import Surface

warnings.simplefilter('ignore')


def areal(surface):
    return {'Sdq': float(surface.Sdq()), 'Sdr': float(surface.Sdr()), 'Sal': float(surface.Sal())}


def main():
    raw_path, filled_path, w, h, dx, dy = sys.argv[1:7]
    w, h, dx, dy = int(w), int(h), float(dx), float(dy)
    raw = np.fromfile(raw_path, '<f8').reshape(h, w)
    filled = np.fromfile(filled_path, '<f8').reshape(h, w)
    missing = np.isnan(raw)
    masked = Surface(np.where(missing, 0.0, raw), dx, dy, mask=missing if missing.any() else None)
    heights = masked.level().height_parameters()
    out = {
        'non_measured': int(missing.sum()),
        'height': {k: float(v) for k, v in heights.items()},
        'areal': areal(Surface(filled, dx, dy)),
        'own_fill': {},
    }
    if missing.any():
        s = Surface(raw, dx, dy).fill_nonmeasured(method='nearest')
        out['own_fill']['nearest'] = areal(s.level())
    print(json.dumps(out))


main()
