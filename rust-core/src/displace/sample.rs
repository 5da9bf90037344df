//! Periodic bicubic sampling of a seamless tile in mm.
//!
//! The tile (`w × h` pixels) covers `W × H` mm on the design, so its pixels are `Δs = W/w` by
//! `Δt = H/h` mm, and — in the frame of every texture of this crate, centred, y up — pixel
//! `(col, row)` lies at `s = (col + ½ − w/2)·Δs`, `t = (h/2 − row − ½)·Δt`. Between pixel
//! centres the height is Keys' cubic convolution (R. Keys, "Cubic convolution interpolation for
//! digital image processing", IEEE Trans. ASSP 29, 1981) with `a = −½` (Catmull–Rom), separable
//! over the 4 × 4 neighbouring pixels: it passes through every pixel value, reproduces
//! quadratics, and is C¹. Indices wrap around the tile (periodic boundary), which is exact for
//! the periodic component: tiled, it has no seam to interpolate across.

use crate::texture::Texture;

/// A seamless tile's heights (mm) over a tile of known size on the design.
#[derive(Debug, Clone, PartialEq)]
pub struct TileSampler {
    heights_mm: Vec<f64>,
    width: usize,
    height: usize,
    pixel_mm: [f64; 2],
}

impl TileSampler {
    /// Samples `tile`'s height with one tile covering `tile_mm` (width, height) on the design.
    pub fn new(tile: &Texture, tile_mm: [f64; 2]) -> TileSampler {
        let (width, height) = tile.size();
        TileSampler {
            heights_mm: tile
                .height_field()
                .heights_mm
                .as_slice()
                .iter()
                .map(|&z| z as f64)
                .collect(),
            width,
            height,
            pixel_mm: [tile_mm[0] / width as f64, tile_mm[1] / height as f64],
        }
    }

    /// The smaller side of a tile pixel on the design, mm.
    pub fn pixel_mm(&self) -> f64 {
        self.pixel_mm[0].min(self.pixel_mm[1])
    }

    /// The height at `(s, t)` mm on the tiled plane (module doc).
    pub fn height_mm(&self, [s, t]: [f64; 2]) -> f64 {
        let (w, h) = (self.width as f64, self.height as f64);
        let x = s / self.pixel_mm[0] + w / 2.0 - 0.5;
        let y = h / 2.0 - 0.5 - t / self.pixel_mm[1];
        let (x0, y0) = (x.floor(), y.floor());
        let (wx, wy) = (keys_weights(x - x0), keys_weights(y - y0));
        let wrap = |i: f64, n: usize| (i as i64).rem_euclid(n as i64) as usize;
        let mut sum = 0.0;
        for (j, wy) in wy.iter().enumerate() {
            let row = wrap(y0 - 1.0 + j as f64, self.height) * self.width;
            let mut along = 0.0;
            for (i, wx) in wx.iter().enumerate() {
                along += wx * self.heights_mm[row + wrap(x0 - 1.0 + i as f64, self.width)];
            }
            sum += wy * along;
        }
        sum
    }
}

/// Weights of the pixels at offsets −1, 0, 1, 2 from the one below a sample `f ∈ [0, 1)` past
/// it: Keys' kernel with `a = −½`.
fn keys_weights(f: f64) -> [f64; 4] {
    let (f2, f3) = (f * f, f * f * f);
    [
        0.5 * (-f3 + 2.0 * f2 - f),
        0.5 * (3.0 * f3 - 5.0 * f2 + 2.0),
        0.5 * (-3.0 * f3 + 4.0 * f2 + f),
        0.5 * (f3 - f2),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use crate::heightfield::{Edges, HeightField};
    use crate::texture::Provenance;

    fn tile(w: usize, h: usize, f: impl Fn(usize, usize) -> f32) -> Texture {
        let height = HeightField::square(Grid::from_fn(w, h, f), 0.01);
        let normals = height.normals(Edges::Periodic);
        Texture::new(
            height,
            normals,
            Grid::filled(w, h, [0.5; 3]),
            Provenance::new("test"),
        )
        .unwrap()
    }

    #[test]
    fn passes_through_pixel_centres_and_repeats_with_the_tile() {
        let (w, h) = (7, 5);
        let t = tile(w, h, |c, r| {
            (c * c) as f32 * 0.01 - (r as f32 * 0.3).sin() + (c * r) as f32 * 0.02
        });
        let sampler = TileSampler::new(&t, [3.5, 2.0]);
        let (ds, dt) = (0.5, 0.4);
        for r in 0..h {
            for c in 0..w {
                let s = (c as f64 + 0.5 - w as f64 / 2.0) * ds;
                let tt = (h as f64 / 2.0 - r as f64 - 0.5) * dt;
                let z = *t.height_field().heights_mm.get(c, r) as f64;
                for (ks, kt) in [(0.0, 0.0), (1.0, 0.0), (-2.0, 3.0)] {
                    let v = sampler.height_mm([s + ks * 3.5, tt + kt * 2.0]);
                    assert!(
                        (v - z).abs() < 1e-12,
                        "({c}, {r}) tile ({ks}, {kt}): {v} vs {z}"
                    );
                }
            }
        }
        // Weights sum to 1 and reproduce a linear ramp between centres.
        for f in [0.0, 0.25, 0.5, 0.9] {
            let wts = keys_weights(f);
            assert!((wts.iter().sum::<f64>() - 1.0).abs() < 1e-15);
            let ramp: f64 = wts
                .iter()
                .enumerate()
                .map(|(i, w)| w * (i as f64 - 1.0))
                .sum();
            assert!((ramp - f).abs() < 1e-15);
        }
        assert_eq!(sampler.pixel_mm(), 0.4);
    }
}
