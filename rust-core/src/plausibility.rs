//! Physical plausibility of a solve: observations and normals that no real surface under the
//! stated lights produces, counted per pixel, folded into the confidence, and reported.
//!
//! Per pixel and light, an observation is *impossible* when it is
//! - **saturated**: a stored sample at its type's full scale (255, 65535, or ≥ 1 for floats) in
//!   any channel — the true radiance is unknown, so the Lambertian fit is biased there; or
//! - **negative**: its linear luminance after dark subtraction and flat field is below
//!   −[`NEGATIVE_LIMIT`] — light cannot be negative, so the dark frame (or a flat field, or the
//!   encoding) does not belong to these images. Sensor noise (σ ≈ 0.002–0.005) stays far above.
//!
//! A normal *faces away* when its z component is not positive: no camera sees such a surface.
//!
//! The confidence of each pixel is multiplied by the share of its observations that are
//! possible, and set to 0 where the normal faces away, so weighted integration and every user of
//! `confidence.tiff` discount them. A capture where more than [`MAX_IMPLAUSIBLE_SHARE`] of the
//! pixels face away or have no possible majority of observations is refused: its result would
//! be noise reported as a surface.

use rayon::prelude::*;

use crate::capture::{Capture, Samples};
use crate::color::luminance;
use crate::error::{Error, Result};
use crate::grid::Grid;

/// Linear intensities below minus this are impossible (a fraction of full scale).
pub const NEGATIVE_LIMIT: f32 = 0.02;

/// Above this share of implausible pixels a capture is refused.
pub const MAX_IMPLAUSIBLE_SHARE: f64 = 0.5;

/// What the check found, in pixels of the capture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Plausibility {
    /// Pixels of the capture.
    pub pixels: usize,
    /// Pixels with at least one saturated observation.
    pub saturated_pixels: usize,
    /// Pixels with at least one negative observation.
    pub negative_pixels: usize,
    /// Pixels whose normal faces away from the camera.
    pub facing_away_pixels: usize,
    /// Pixels that face away or whose observations are mostly impossible.
    pub implausible_pixels: usize,
}

/// Counts the impossible observations and normals of `capture` solved as `normals`, lowering
/// `confidence` accordingly (see the module doc).
pub fn check(
    capture: &Capture,
    normals: &Grid<[f32; 3]>,
    confidence: &mut Grid<f32>,
) -> Plausibility {
    let (width, lights) = (capture.width(), capture.frames().len());
    let rows: Vec<Plausibility> = confidence
        .as_mut_slice()
        .par_chunks_mut(width)
        .enumerate()
        .map_init(
            || [(); 3].map(|_| vec![0f32; lights * width]),
            |[red, green, blue], (row, confidence_row)| {
                capture.linear_rows(row, 0..width, [red, green, blue]);
                let (red, green, blue) = (&*red, &*green, &*blue);
                let mut found = Plausibility {
                    pixels: width,
                    ..Plausibility::default()
                };
                for (col, confidence) in confidence_row.iter_mut().enumerate() {
                    let (mut saturated, mut negative) = (0, 0);
                    for (k, frame) in capture.frames().iter().enumerate() {
                        if is_saturated(
                            &frame.samples,
                            (row * width + col) * frame.channels,
                            frame.channels,
                        ) {
                            saturated += 1;
                        } else if luminance([red, green, blue].map(|c| c[k * width + col]))
                            < -NEGATIVE_LIMIT
                        {
                            negative += 1;
                        }
                    }
                    let n_z = normals.get(col, row)[2];
                    let facing_away = n_z.is_nan() || n_z <= 0.0;
                    let possible = lights - saturated - negative;
                    found.saturated_pixels += usize::from(saturated > 0);
                    found.negative_pixels += usize::from(negative > 0);
                    found.facing_away_pixels += usize::from(facing_away);
                    found.implausible_pixels += usize::from(facing_away || 2 * possible < lights);
                    *confidence *= if facing_away {
                        0.0
                    } else {
                        possible as f32 / lights as f32
                    };
                }
                found
            },
        )
        .collect();
    rows.into_iter()
        .fold(Plausibility::default(), |a, b| Plausibility {
            pixels: a.pixels + b.pixels,
            saturated_pixels: a.saturated_pixels + b.saturated_pixels,
            negative_pixels: a.negative_pixels + b.negative_pixels,
            facing_away_pixels: a.facing_away_pixels + b.facing_away_pixels,
            implausible_pixels: a.implausible_pixels + b.implausible_pixels,
        })
}

// `contains` on bytes calls `memchr`, whose setup dwarfs three compares (measured above).
#[allow(clippy::manual_contains)]
fn is_saturated(samples: &Samples, start: usize, channels: usize) -> bool {
    let range = start..start + channels;
    match samples {
        // Not `contains`: 200 instructions per pixel of 8 images (3 % of a run) went to `memchr`.
        Samples::U8(s) => s[range].iter().any(|&v| v == u8::MAX),
        Samples::U16(s) => s[range].iter().any(|&v| v == u16::MAX),
        Samples::F32(s) => s[range].iter().any(|&v| v >= 1.0),
    }
}

impl Plausibility {
    fn percent(&self, count: usize) -> f64 {
        100.0 * count as f64 / self.pixels.max(1) as f64
    }

    /// One message per kind of impossible data found, with its share of the pixels and what it
    /// usually means.
    pub fn warnings(&self) -> Vec<String> {
        let mut warnings = Vec::new();
        if self.saturated_pixels > 0 {
            warnings.push(format!(
                "{:.2} % of the pixels are saturated in at least one image (their confidence is lowered): lower the exposure or the LED brightness",
                self.percent(self.saturated_pixels)
            ));
        }
        if self.negative_pixels > 0 {
            warnings.push(format!(
                "{:.2} % of the pixels are darker than the dark frame in at least one image (their confidence is lowered): is the dark frame from this capture, and the encoding right?",
                self.percent(self.negative_pixels)
            ));
        }
        if self.facing_away_pixels > 0 {
            warnings.push(format!(
                "{:.2} % of the normals face away from the camera (confidence 0 there)",
                self.percent(self.facing_away_pixels)
            ));
        }
        warnings
    }

    /// Refuses a capture whose pixels are mostly implausible; `source` names it.
    pub fn refuse_if_mostly_implausible(&self, source: &std::path::Path) -> Result<()> {
        let share = self.implausible_pixels as f64 / self.pixels.max(1) as f64;
        if share > MAX_IMPLAUSIBLE_SHARE {
            let mut message = format!(
                "{:.0} % of the pixels are physically impossible (normals facing away, or most observations saturated or below the dark frame), so there is no surface to report",
                100.0 * share
            );
            for warning in self.warnings() {
                message.push_str("; ");
                message.push_str(&warning);
            }
            return Err(Error::Image {
                path: source.to_owned(),
                message,
            });
        }
        Ok(())
    }

    /// As written into `report.json`.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "pixels": self.pixels,
            "saturated_percent": self.percent(self.saturated_pixels),
            "below_dark_percent": self.percent(self.negative_pixels),
            "facing_away_percent": self.percent(self.facing_away_pixels),
            "implausible_percent": self.percent(self.implausible_pixels),
        })
    }
}
