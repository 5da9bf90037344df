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

use std::ops::Range;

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
    // Otherwise no observation is negative, and the linear rows need not be computed.
    let may_be_negative = capture.can_be_negative();
    let rows: Vec<Plausibility> = confidence
        .as_mut_slice()
        .par_chunks_mut(width)
        .enumerate()
        .map_init(
            || {
                let channels = [(); 3].map(|_| vec![0f32; lights * width]);
                (channels, vec![0usize; width], vec![0usize; width])
            },
            |([red, green, blue], saturated, negative), (row, confidence_row)| {
                if may_be_negative {
                    capture.linear_rows(row, 0..width, [red, green, blue]);
                }
                saturated.fill(0);
                negative.fill(0);
                // Light by light over the row: each image's samples are contiguous, and the
                // sample type is matched once per image instead of once per pixel.
                for (k, frame) in capture.frames().iter().enumerate() {
                    let pixels = k * width..(k + 1) * width;
                    let rgb = red[pixels.clone()]
                        .iter()
                        .zip(&green[pixels.clone()])
                        .zip(&blue[pixels]);
                    let counts = saturated.iter_mut().zip(negative.iter_mut());
                    let start = row * width * frame.channels;
                    for_each_saturation(
                        &frame.samples,
                        start..start + width * frame.channels,
                        frame.channels,
                        counts.zip(rgb),
                        |((saturated, negative), ((&r, &g), &b)), is_saturated| {
                            if is_saturated {
                                *saturated += 1;
                            } else if may_be_negative && luminance([r, g, b]) < -NEGATIVE_LIMIT {
                                *negative += 1;
                            }
                        },
                    );
                }
                let mut found = Plausibility {
                    pixels: width,
                    ..Plausibility::default()
                };
                for (col, confidence) in confidence_row.iter_mut().enumerate() {
                    let (saturated, negative) = (saturated[col], negative[col]);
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

/// Calls `visit` with each item of `items` and whether the matching pixel of `samples[range]`
/// (`channels` samples each) is saturated in any channel.
#[allow(clippy::manual_contains)] // see the U8 arm
fn for_each_saturation<T>(
    samples: &Samples,
    range: Range<usize>,
    channels: usize,
    items: impl Iterator<Item = T>,
    mut visit: impl FnMut(T, bool),
) {
    match samples {
        // Compares, not `contains`: for bytes it calls `memchr`, whose setup dwarfs three
        // compares (200 instructions per pixel of 8 images, 3 % of a run).
        Samples::U8(s) => {
            for (item, pixel) in items.zip(s[range].chunks_exact(channels)) {
                visit(
                    item,
                    pixel.iter().fold(false, |any, &v| any | (v == u8::MAX)),
                );
            }
        }
        Samples::U16(s) => {
            for (item, pixel) in items.zip(s[range].chunks_exact(channels)) {
                visit(
                    item,
                    pixel.iter().fold(false, |any, &v| any | (v == u16::MAX)),
                );
            }
        }
        Samples::F32(s) => {
            for (item, pixel) in items.zip(s[range].chunks_exact(channels)) {
                visit(item, pixel.iter().any(|&v| v >= 1.0));
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::frame::Frame;
    use crate::capture::manifest::{Manifest, ManifestFields};
    use crate::color::Encoding;
    use crate::lights::LightModel;
    use nalgebra::Vector3;

    /// A capture of `lights` RGB 8-bit images and (`with_dark`) a dark frame, with saturated
    /// channels and samples darker than the dark frame scattered over it, and normals some of
    /// which face away.
    fn awkward_capture(
        width: usize,
        height: usize,
        lights: usize,
        with_dark: bool,
    ) -> (Capture, Grid<[f32; 3]>) {
        // Scattered values, single channels at full scale in some images, and a dark frame that is
        // brighter than most images at some pixels.
        let sample = |k: usize, i: usize| {
            let (pixel, channel) = (i / 3, i % 3);
            let (c, r) = (pixel % width, pixel / width);
            // One channel at full scale saturates the pixel.
            if (c + 2 * r + k).is_multiple_of(13) && channel == (c + k) % 3 {
                255
            } else {
                (((pixel * 37 + k * 101 + channel * 17) * 2654435761usize) >> 9) % 250
            }
        };
        let frames = (0..lights)
            .map(|k| Frame {
                width,
                height,
                channels: 3,
                samples: Samples::U8(
                    (0..width * height * 3)
                        .map(|i| sample(k, i) as u8)
                        .collect(),
                ),
            })
            .collect();
        let dark_sample = |i: usize| {
            let (c, r) = ((i / 3) % width, i / 3 / width);
            if (3 * c + r) % 7 == 0 {
                200
            } else {
                30
            }
        };
        let dark = Frame {
            width,
            height,
            channels: 3,
            samples: Samples::U8(
                (0..width * height * 3)
                    .map(|i| dark_sample(i) as u8)
                    .collect(),
            ),
        };
        let fields = ManifestFields {
            pixel_size_mm: 0.015,
            encoding: Encoding::Srgb,
            lights: LightModel::Distant {
                directions: (0..lights)
                    .map(|k| {
                        let a = k as f64 * std::f64::consts::TAU / lights as f64;
                        Vector3::new(a.cos() * 0.6, a.sin() * 0.6, 0.8)
                    })
                    .collect(),
            },
            images: (0..lights).map(|k| format!("led_{k}.png")).collect(),
            dark: with_dark.then(|| "dark.png".into()),
            flat_field: None,
        };
        let manifest = Manifest::new(std::path::Path::new("test"), fields).unwrap();
        let normals = Grid::from_fn(width, height, |c, r| match (c * 7 + r * 3) % 11 {
            0 => [0.0, 0.6, -0.8],
            1 => [f32::NAN; 3],
            2 => [0.0, 1.0, 0.0],
            _ => [0.0, 0.6, 0.8],
        });
        let dark = with_dark.then_some(dark);
        (Capture::new(manifest, frames, dark).unwrap(), normals)
    }

    #[test]
    fn counts_and_confidence_equal_a_per_pixel_evaluation_of_the_rules() {
        // With a dark frame negative observations occur; without one the linear rows are
        // skipped, and the rules must still hold.
        for with_dark in [true, false] {
            check_against_the_rules(with_dark);
        }
    }

    fn check_against_the_rules(with_dark: bool) {
        let (width, height, lights) = (67, 9, 8);
        let (capture, normals) = awkward_capture(width, height, lights, with_dark);
        let mut confidence = Grid::from_fn(width, height, |c, r| 0.5 + 0.01 * (c + r) as f32);
        let before = confidence.clone();
        let found = check(&capture, &normals, &mut confidence);

        // The module doc's rules, pixel by pixel, from the stored samples and the linear rows.
        let mut expected = Plausibility {
            pixels: width * height,
            ..Plausibility::default()
        };
        for row in 0..height {
            let linear = capture.linear_row_rgb(row);
            for col in 0..width {
                let (mut saturated, mut negative) = (0, 0);
                for (k, frame) in capture.frames().iter().enumerate() {
                    let Samples::U8(samples) = &frame.samples else {
                        unreachable!()
                    };
                    let at = (row * width + col) * 3;
                    if samples[at..at + 3].contains(&255) {
                        saturated += 1;
                    } else if luminance(linear[k * width + col]) < -NEGATIVE_LIMIT {
                        negative += 1;
                    }
                }
                let n_z = normals.get(col, row)[2];
                let facing_away = n_z.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater);
                let possible = lights - saturated - negative;
                expected.saturated_pixels += usize::from(saturated > 0);
                expected.negative_pixels += usize::from(negative > 0);
                expected.facing_away_pixels += usize::from(facing_away);
                expected.implausible_pixels += usize::from(facing_away || 2 * possible < lights);
                let share = if facing_away {
                    0.0
                } else {
                    possible as f32 / lights as f32
                };
                assert_eq!(
                    confidence.get(col, row).to_bits(),
                    (before.get(col, row) * share).to_bits(),
                    "({col}, {row})"
                );
            }
        }
        assert_eq!(found, expected);
        // The capture exercises every rule; negatives, and with them pixels whose observations
        // are mostly impossible, need the dark frame.
        assert!(found.saturated_pixels > 0 && found.facing_away_pixels > 0);
        assert_eq!(found.negative_pixels > 0, with_dark);
        assert_eq!(
            found.implausible_pixels > found.facing_away_pixels,
            with_dark
        );
    }
}
