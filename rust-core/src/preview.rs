//! The preview image of a texture: shaded relief, albedo and normal map side by side, for
//! judging a scan at a glance, over a legend: a scale bar in mm and the height ramp of the
//! relief's tint with the heights at its ends.

use std::path::Path;

use image::imageops::{self, FilterType as ResizeFilter};
use image::{ExtendedColorType, ImageBuffer, Luma, Rgb, RgbImage};
use rayon::prelude::*;

use crate::color::Encoding;
use crate::error::Result;
use crate::formats::maps::{finite_normal, write_png};
use crate::grid::Grid;
use crate::heightfield::HeightField;
use crate::plots::{draw_labels, Align, Label};
use crate::rounding::round;

/// Widest preview panel: three side by side with the gaps stay near 1920 px, and the common
/// 640-px camera frame is shown 1:1, without resampling.
const PANEL_MAX_WIDTH: u32 = 640;
const PANEL_MAX_HEIGHT: u32 = 960;
/// Smaller inputs are enlarged (nearest neighbour, whole factors) up to about this width.
const PANEL_MIN_WIDTH: u32 = 320;
const PANEL_GAP: u32 = 8;
const PREVIEW_BACKGROUND: Rgb<u8> = Rgb([40, 40, 40]);

/// The legend strip under the panels.
const LEGEND_HEIGHT: u32 = 48;
/// The scale bar's and the ramp's distance from the canvas' left edge, px.
const LEGEND_MARGIN: u32 = 10;
/// The scale bar aims at this share of the relief panel's width, rounded down to 1, 2 or
/// 5 × 10ⁿ mm.
const BAR_SHARE: f64 = 0.2;
const BAR_TOP: u32 = 12;
const BAR_THICKNESS: u32 = 6;
/// Pure white: only the bar has it (the labels are grey).
const BAR_COLOUR: [u8; 3] = [255, 255, 255];
const LABEL_COLOUR: [u8; 3] = [225, 225, 225];
const LABEL_PX: f64 = 17.0;
/// Room kept right of the bar for its label, px.
const BAR_LABEL_ROOM: u32 = 88;
const RAMP_TOP: u32 = 8;
const RAMP_THICKNESS: u32 = 10;
const RAMP_MAX_WIDTH: u32 = 240;
const RAMP_MIN_WIDTH: u32 = 48;
/// The brightness of flat ground in the relief (its shade is sin 45°): the ramp shows the tint
/// as flat ground of that height appears.
const FLAT_BRIGHTNESS: f32 = 0.12 + 0.98 * std::f32::consts::FRAC_1_SQRT_2;

/// A preview for judging a scan at a glance: shaded relief of the height field, the albedo, and
/// the normal map ((n + 1)/2, OpenGL), side by side at one panel size, the whole at most about
/// 1920 px wide.
///
/// The relief is a hillshade lit from the upper left at 45° elevation. Slopes are scaled so that
/// the 90th percentile of the gradient magnitude becomes 45°: micro-textures with slopes of a
/// fraction of a degree show as clearly as rough ones (the relief is qualitative, not to scale).
/// It is tinted by height (blue low, amber high, 2nd to 98th percentile) so that form and
/// texture read apart. A larger field is shaded after downscaling, so the relief shown is the
/// one visible at the panel's resolution rather than averaged-out pixel noise.
///
/// Under the panels, a strip of [`LEGEND_HEIGHT`] px holds a scale bar (pure white, 1, 2 or
/// 5 × 10ⁿ mm, about a fifth of a panel's width, as many pixels long as that length over the
/// panels' pixel size, rounded to the nearest pixel; labelled in mm, or µm under 1 mm) and the
/// tint's ramp with the heights of its two ends in µm (mm from 1 mm), the 2nd and 98th
/// percentiles of the heights shown.
pub fn render_preview(
    height: &HeightField,
    albedo: &Grid<[f32; 3]>,
    normals: &Grid<[f32; 3]>,
) -> RgbImage {
    render(height, albedo, normals).0
}

/// [`render_preview`] and the legend's labels as drawn.
fn render(
    height: &HeightField,
    albedo: &Grid<[f32; 3]>,
    normals: &Grid<[f32; 3]>,
) -> (RgbImage, Vec<Label>) {
    let (w, h) = (height.width().max(1) as u32, height.height().max(1) as u32);
    let shrink = f64::min(
        PANEL_MAX_WIDTH as f64 / w as f64,
        PANEL_MAX_HEIGHT as f64 / h as f64,
    )
    .min(1.0);
    let (pw, ph) = (
        (w as f64 * shrink).round().max(1.0) as u32,
        (h as f64 * shrink).round().max(1.0) as u32,
    );
    let enlarge = (PANEL_MIN_WIDTH / pw).min(PANEL_MAX_HEIGHT / ph).max(1);

    let (relief, tint_range) = shaded_relief(
        &resized_heights(height, pw, ph),
        height.pixel_size_mm * w as f64 / pw as f64,
    );
    let srgb = |v| Encoding::Srgb.encode_u8(v);
    let albedo_panel = rgb_panel(albedo, pw, ph, |[r, g, b]| [srgb(r), srgb(g), srgb(b)]);
    let normal_panel = rgb_panel(normals, pw, ph, |n| {
        let [x, y, z] = finite_normal(n);
        let level = |c: f32| unit_to_u8((c + 1.0) * 0.5);
        [level(x), level(y), level(z)]
    });

    let (cw, ch) = (pw * enlarge, ph * enlarge);
    let mut canvas = RgbImage::from_pixel(
        3 * cw + 2 * PANEL_GAP,
        ch + LEGEND_HEIGHT,
        PREVIEW_BACKGROUND,
    );
    let canvas_row = canvas.width() as usize * 3;
    for (k, panel) in [relief, albedo_panel, normal_panel].into_iter().enumerate() {
        let panel = if enlarge > 1 {
            imageops::resize(&panel, cw, ch, ResizeFilter::Nearest)
        } else {
            panel
        };
        // Row by row: the generic `imageops::replace` went pixel by pixel (1.5 % of a run).
        let (x, row) = (k * (cw + PANEL_GAP) as usize * 3, cw as usize * 3);
        for (to, from) in canvas
            .chunks_exact_mut(canvas_row)
            .zip(panel.chunks_exact(row))
        {
            to[x..x + row].copy_from_slice(from);
        }
    }
    // The panels' pixel in mm (along x; rounding the panel's sides can make y's differ by
    // under half a pixel over the field).
    let panel_pixel_mm = height.pixel_size_mm * w as f64 / cw as f64;
    let labels = draw_legend(&mut canvas, (cw, ch), panel_pixel_mm, tint_range);
    (canvas, labels)
}

/// Draws the legend into the strip below the panels (`panel`: a panel's width and height, px)
/// and returns its labels: the scale bar's, then the ramp's low and high ends, then the
/// panels' names where there is room for them.
fn draw_legend(
    canvas: &mut RgbImage,
    (panel_width, top): (u32, u32),
    panel_pixel_mm: f64,
    (low_mm, high_mm): (f32, f32),
) -> Vec<Label> {
    let (width, height) = canvas.dimensions();
    let mut fill = |x0: u32, y0: u32, w: u32, h: u32, rgb: &dyn Fn(u32) -> [u8; 3]| {
        for x in x0..(x0 + w).min(width) {
            let colour = Rgb(rgb(x - x0));
            for y in y0..y0 + h {
                canvas.put_pixel(x, y, colour);
            }
        }
    };
    let label = |text: String, at: (u32, u32), align: Align| Label {
        text,
        at: (at.0 as i32, at.1 as i32),
        align,
        size: LABEL_PX,
        rgb: LABEL_COLOUR,
    };
    let bar = scale_bar(BAR_SHARE * panel_width as f64 * panel_pixel_mm);
    let bar_px = (bar.mm() / panel_pixel_mm).round().max(1.0) as u32;
    fill(LEGEND_MARGIN, top + BAR_TOP, bar_px, BAR_THICKNESS, &|_| {
        BAR_COLOUR
    });
    let mut labels = vec![label(
        bar.to_string(),
        (LEGEND_MARGIN + bar_px + 8, top + BAR_TOP - 5),
        Align::Left,
    )];

    let ramp_left = LEGEND_MARGIN + bar_px + BAR_LABEL_ROOM;
    let ramp_width = RAMP_MAX_WIDTH.min(width.saturating_sub(ramp_left + LEGEND_MARGIN));
    if ramp_width >= RAMP_MIN_WIDTH {
        let last = (ramp_width - 1) as f32;
        fill(
            ramp_left,
            top + RAMP_TOP,
            ramp_width,
            RAMP_THICKNESS,
            &|x| height_tint(x as f32 / last).map(|c| unit_to_u8(c * FLAT_BRIGHTNESS)),
        );
        let below = top + RAMP_TOP + RAMP_THICKNESS + 3;
        labels.push(label(height_label(low_mm), (ramp_left, below), Align::Left));
        let right = ramp_left + ramp_width - 1;
        labels.push(label(height_label(high_mm), (right, below), Align::Right));
        // The panels' names, where the ramp leaves the strip under them free.
        if right + 2 * PANEL_GAP < panel_width {
            for (k, name) in [(1, "albedo"), (2, "normal map (OpenGL)")] {
                let centre = k * (panel_width + PANEL_GAP) + panel_width / 2;
                labels.push(label(
                    name.into(),
                    (centre, top + BAR_TOP - 3),
                    Align::Centre,
                ));
            }
        }
    }
    if let Err(error) = draw_labels(canvas, (width, height), &labels) {
        // Text into memory with the embedded font fails only by a bug; the bar and ramp stay.
        debug_assert!(false, "{error}");
    }
    labels
}

/// A scale bar's length, `mantissa` × 10^`exponent` mm with `mantissa` 1, 2 or 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct ScaleBar {
    mantissa: u32,
    exponent: i32,
}

impl ScaleBar {
    fn mm(self) -> f64 {
        self.mantissa as f64 * 10f64.powi(self.exponent)
    }
}

/// The longest 1, 2 or 5 × 10ⁿ mm not over `target_mm` (1 mm for a target that is not a
/// positive number).
fn scale_bar(target_mm: f64) -> ScaleBar {
    if !(target_mm > 0.0 && target_mm.is_finite()) {
        return ScaleBar {
            mantissa: 1,
            exponent: 0,
        };
    }
    let exponent = target_mm.log10().floor() as i32;
    let decade = 10f64.powi(exponent);
    // log10 can land a hair off an exact power of ten; the mantissa is chosen with a margin.
    let mantissa = [5, 2, 1]
        .into_iter()
        .find(|&m| m as f64 * decade <= target_mm * (1.0 + 1e-9))
        .unwrap_or(1);
    ScaleBar { mantissa, exponent }
}

impl std::fmt::Display for ScaleBar {
    /// In mm from 1 mm, in µm below (`2 mm`, `500 µm`, `0.05 µm`).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (value, unit) = if self.exponent >= 0 {
            (self.mantissa as f64 * 10f64.powi(self.exponent), "mm")
        } else {
            (self.mantissa as f64 * 10f64.powi(self.exponent + 3), "µm")
        };
        let places = (-(self.exponent + 3)).max(0) as usize;
        let places = if unit == "mm" { 0 } else { places };
        write!(f, "{value:.places$} {unit}")
    }
}

/// A height for the ramp's ends: signed, three significant digits, in µm below 1 mm and in mm
/// from there (`−12.3 µm`, `+1.25 mm`, `0 µm`).
fn height_label(mm: f32) -> String {
    let mm = mm as f64;
    if !mm.is_finite() {
        return "–".into();
    }
    let (value, unit) = if mm.abs() >= 1.0 {
        (mm, "mm")
    } else {
        (mm * 1e3, "µm")
    };
    let magnitude = value.abs();
    let places = if magnitude > 0.0 {
        (2 - magnitude.log10().floor() as i32).max(0) as usize
    } else {
        0
    };
    let digits = format!("{magnitude:.places$}");
    // A value that rounds to zero is shown unsigned.
    let sign = match value {
        v if digits.bytes().all(|b| b == b'0' || b == b'.') || v == 0.0 => "",
        v if v < 0.0 => "\u{2212}",
        _ => "+",
    };
    format!("{sign}{digits} {unit}")
}

/// Writes [`render_preview`] as an 8-bit RGB PNG, atomically.
pub fn write_preview_png(
    path: &Path,
    height: &HeightField,
    albedo: &Grid<[f32; 3]>,
    normals: &Grid<[f32; 3]>,
) -> Result<()> {
    let preview = render_preview(height, albedo, normals);
    write_png(
        path,
        preview.as_raw(),
        preview.width() as usize,
        preview.height() as usize,
        ExtendedColorType::Rgb8,
    )
}

/// The height field at `pw × ph`, non-finite cells replaced by the mean (box-filtered when
/// shrinking, so no sample is skipped).
fn resized_heights(height: &HeightField, pw: u32, ph: u32) -> ImageBuffer<Luma<f32>, Vec<f32>> {
    let (w, h) = (height.width() as u32, height.height() as u32);
    let data = height.heights_mm.as_slice();
    let (sum, count) = data
        .iter()
        .filter(|z| z.is_finite())
        .fold((0.0, 0usize), |(sum, count), &z| {
            (sum + z as f64, count + 1)
        });
    let mean = if count == 0 { 0.0 } else { sum / count as f64 };
    let clean = |z: f32| if z.is_finite() { z } else { mean as f32 };
    let resized = if w == 0 || h == 0 {
        vec![0.0; (pw * ph) as usize]
    } else if (w, h) == (pw, ph) {
        data.iter().map(|&z| clean(z)).collect()
    } else {
        let sides = ((w as usize, h as usize), (pw as usize, ph as usize));
        box_shrink(data.as_chunks::<1>().0, sides, |[z]| [clean(z)])
            .into_iter()
            .map(|[z]| z)
            .collect()
    };
    ImageBuffer::from_raw(pw, ph, resized).expect("pw × ph heights")
}

/// `source` (`w × h` cells, row-major) shrunk to `pw × ph` (each side at most its source's) by
/// area averaging: each output cell is the mean of the source area it covers, cells cut by its
/// edges weighted by their overlap, so no sample is skipped or counted twice; `read` maps a
/// source cell on the way (e.g. non-finite to 0). Rows in parallel, then output rows.
fn box_shrink<const N: usize>(
    source: &[[f32; N]],
    ((w, h), (pw, ph)): ((usize, usize), (usize, usize)),
    read: impl Fn([f32; N]) -> [f32; N] + Sync,
) -> Vec<[f32; N]> {
    let accumulate = |sum: &mut [f32; N], weight: f32, cell: [f32; N]| {
        for (s, c) in sum.iter_mut().zip(cell) {
            *s += weight * c;
        }
    };
    let (columns, rows) = (coverage(w, pw), coverage(h, ph));
    let mut narrow = vec![[0f32; N]; h * pw];
    narrow
        .par_chunks_mut(pw)
        .zip(source.par_chunks(w))
        .for_each(|(out, row)| {
            for (sum, (first, weights)) in out.iter_mut().zip(&columns) {
                for (&weight, &cell) in weights.iter().zip(&row[*first..]) {
                    accumulate(sum, weight, read(cell));
                }
            }
        });
    let mut shrunk = vec![[0f32; N]; pw * ph];
    shrunk
        .par_chunks_mut(pw)
        .zip(rows.par_iter())
        .for_each(|(out, (first, weights))| {
            for (k, &weight) in weights.iter().enumerate() {
                let row = &narrow[(first + k) * pw..][..pw];
                for (sum, &cell) in out.iter_mut().zip(row) {
                    accumulate(sum, weight, cell);
                }
            }
        });
    shrunk
}

/// For each of `m` output cells spanning `n ≥ m` source cells: the first source cell it covers
/// and every covered cell's share of its area (the shares sum to 1).
fn coverage(n: usize, m: usize) -> Vec<(usize, Vec<f32>)> {
    let scale = n as f64 / m as f64;
    (0..m)
        .map(|j| {
            let (start, end) = (j as f64 * scale, (j + 1) as f64 * scale);
            let first = start.floor() as usize;
            let last = (end.ceil() as usize).min(n);
            let shares = (first..last)
                .map(|i| ((end.min(i as f64 + 1.0) - start.max(i as f64)) / scale) as f32)
                .collect();
            (first, shares)
        })
        .collect()
}

/// Hillshade of `heights` (grid spacing `pixel_mm`), see [`render_preview`]; rows in parallel,
/// in f32 (a display of 8-bit levels). Also returns the heights the tint's ends stand for, mm.
fn shaded_relief(
    heights: &ImageBuffer<Luma<f32>, Vec<f32>>,
    pixel_mm: f64,
) -> (RgbImage, (f32, f32)) {
    let (w, h) = (heights.width() as usize, heights.height() as usize);
    let z = heights.as_raw();
    let pixel_mm = pixel_mm as f32;
    // Central differences (one-sided at the border); y is up, against the row index.
    let mut gradients = vec![[0f32; 2]; w * h];
    gradients
        .par_chunks_mut(w.max(1))
        .enumerate()
        .for_each(|(r, out)| {
            let (up, down) = (r.saturating_sub(1), (r + 1).min(h - 1));
            let (row, above, below) = (&z[r * w..][..w], &z[up * w..][..w], &z[down * w..][..w]);
            let dy = (down - up) as f32 * pixel_mm;
            for (c, gradient) in out.iter_mut().enumerate() {
                let (left, right) = (c.saturating_sub(1), (c + 1).min(w - 1));
                let dx = (right - left) as f32 * pixel_mm;
                *gradient = [
                    if dx > 0.0 {
                        (row[right] - row[left]) / dx
                    } else {
                        0.0
                    },
                    if dy > 0.0 {
                        (above[c] - below[c]) / dy
                    } else {
                        0.0
                    },
                ];
            }
        });
    // The 90th percentile of |∇z|, as the root of that of |∇z|².
    let mut squared: Vec<f32> = gradients
        .par_iter()
        .map(|&[gx, gy]| gx * gx + gy * gy)
        .collect();
    let p90 = percentile(&mut squared, 0.9).sqrt();
    let gain = if p90 > 0.0 && p90.is_finite() {
        1.0 / p90
    } else {
        1.0
    };
    let mut levels = z.clone();
    let (low, high) = (percentile(&mut levels, 0.02), percentile(&mut levels, 0.98));
    let light = {
        let (azimuth, elevation) = (135f32.to_radians(), 45f32.to_radians());
        [
            azimuth.cos() * elevation.cos(),
            azimuth.sin() * elevation.cos(),
            elevation.sin(),
        ]
    };
    let mut image = RgbImage::new(w as u32, h as u32);
    image
        .par_chunks_mut(3 * w.max(1))
        .zip(gradients.par_chunks(w.max(1)).zip(z.par_chunks(w.max(1))))
        .for_each(|(pixels, (gradients, levels))| {
            for ((pixel, &[gx, gy]), &level) in
                pixels.chunks_exact_mut(3).zip(gradients).zip(levels)
            {
                let (nx, ny) = (-gain * gx, -gain * gy);
                let shade = ((nx * light[0] + ny * light[1] + light[2])
                    / (nx * nx + ny * ny + 1.0).sqrt())
                .max(0.0);
                let t = if high > low {
                    ((level - low) / (high - low)).clamp(0.0, 1.0)
                } else {
                    0.5
                };
                // Flat ground (shade ≈ 0.71) sits at about 80 % brightness (FLAT_BRIGHTNESS);
                // shadows keep some tint.
                let brightness = 0.12 + 0.98 * shade;
                let tint = height_tint(t);
                for (out, c) in pixel.iter_mut().zip(tint) {
                    *out = unit_to_u8(c * brightness);
                }
            }
        });
    (image, (low, high))
}

/// `v` (clamped to [0, 1]; NaN → 0) as the nearest 8-bit level.
#[inline]
fn unit_to_u8(v: f32) -> u8 {
    // `as` saturates and maps NaN to 0; + 0.5 then truncation rounds the non-negative value to
    // nearest (one level high only for a product within an f32 ulp below a half: a display).
    (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

/// A muted blue → grey → amber ramp (display values, 0..1) for the height tint.
#[inline]
fn height_tint(t: f32) -> [f32; 3] {
    const LOW: [f32; 3] = [0.62, 0.78, 1.0];
    const MID: [f32; 3] = [0.92, 0.92, 0.90];
    const HIGH: [f32; 3] = [1.0, 0.80, 0.52];
    let (a, b, s) = if t < 0.5 {
        (LOW, MID, t * 2.0)
    } else {
        (MID, HIGH, t * 2.0 - 1.0)
    };
    [
        a[0] + (b[0] - a[0]) * s,
        a[1] + (b[1] - a[1]) * s,
        a[2] + (b[2] - a[2]) * s,
    ]
}

/// `map` at `pw × ph`, averaged in linear f32 before `encode` turns a cell into 8-bit RGB.
fn rgb_panel(
    map: &Grid<[f32; 3]>,
    pw: u32,
    ph: u32,
    encode: impl Fn([f32; 3]) -> [u8; 3] + Sync,
) -> RgbImage {
    let (w, h) = (map.width() as u32, map.height() as u32);
    let finite = |c: [f32; 3]| c.map(|v| if v.is_finite() { v } else { 0.0 });
    let mut panel = RgbImage::new(pw, ph);
    if (w, h) == (pw, ph) {
        let row = (w as usize).max(1);
        panel
            .par_chunks_mut(3 * row)
            .zip(map.as_slice().par_chunks(row))
            .for_each(|(out, cells)| {
                for (out, &c) in out.chunks_exact_mut(3).zip(cells) {
                    out.copy_from_slice(&encode(finite(c)));
                }
            });
        return panel;
    }
    if w == 0 || h == 0 {
        return RgbImage::from_pixel(pw, ph, PREVIEW_BACKGROUND);
    }
    let sides = ((w as usize, h as usize), (pw as usize, ph as usize));
    let shrunk = box_shrink(map.as_slice(), sides, finite);
    for (out, &c) in panel.pixels_mut().zip(&shrunk) {
        *out = Rgb(encode(c));
    }
    panel
}

/// The `q`-quantile of `values` (reorders them); 0 when empty.
fn percentile(values: &mut [f32], q: f64) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let k = round((values.len() - 1) as f64 * q) as usize;
    *values.select_nth_unstable_by(k, f32::total_cmp).1
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A test surface: a dome with a few µm of ridges and a scratch on a 20 × 15 mm tile.
    fn test_scan(w: usize, h: usize) -> (HeightField, Grid<[f32; 3]>, Grid<[f32; 3]>) {
        let pixel = 20.0 / w as f64;
        let plane = crate::lights::SamplePlane {
            width: w,
            height: h,
            pixel_size_mm: pixel,
        };
        let z = |x: f64, y: f64| {
            let dome = 0.05 * (-(x * x + y * y) / 40.0).exp();
            let ridges = 0.004 * (x * 2.5 + 0.3 * y).sin();
            let scratch = -0.01 * (-((y - 0.4 * x - 2.0) / 0.15).powi(2)).exp();
            dome + ridges + scratch
        };
        let heights = Grid::from_fn(w, h, |c, r| {
            let (x, y) = plane.position_mm(c, r);
            z(x, y) as f32
        });
        let normals = Grid::from_fn(w, h, |c, r| {
            let (x, y) = plane.position_mm(c, r);
            let e = 1e-4;
            let gx = (z(x + e, y) - z(x - e, y)) / (2.0 * e);
            let gy = (z(x, y + e) - z(x, y - e)) / (2.0 * e);
            let l = (gx * gx + gy * gy + 1.0).sqrt();
            [(-gx / l) as f32, (-gy / l) as f32, (1.0 / l) as f32]
        });
        let albedo = Grid::from_fn(w, h, |c, r| {
            let (x, y) = plane.position_mm(c, r);
            let spot = if (x - 4.0).hypot(y + 3.0) < 2.0 {
                0.5
            } else {
                1.0
            };
            [0.45 * spot as f32, 0.3, 0.2 + 0.05 * (x as f32 / 10.0)]
        });
        (HeightField::square(heights, pixel), albedo, normals)
    }

    #[test]
    fn preview_layout() {
        for (w, h) in [(640, 480), (1600, 1200), (100, 80), (3, 2)] {
            let (height, albedo, normals) = test_scan(w, h);
            let preview = render_preview(&height, &albedo, &normals);
            assert!(
                preview.width() <= 1920 + 2 * PANEL_GAP,
                "{w}×{h} → {}",
                preview.width()
            );
            let panel = (preview.width() - 2 * PANEL_GAP) / 3;
            assert_eq!(preview.width(), 3 * panel + 2 * PANEL_GAP);
            let panel_height = preview.height() - LEGEND_HEIGHT;
            assert!((panel_height as f64 / panel as f64 - h as f64 / w as f64).abs() < 0.05);
            if w == 640 {
                // The relief has contrast, the gaps are background.
                let lum: Vec<u8> = (0..panel)
                    .map(|x| preview.get_pixel(x, preview.height() / 2)[1])
                    .collect();
                let (lo, hi) = (lum.iter().min().unwrap(), lum.iter().max().unwrap());
                assert!(hi - lo > 60, "relief contrast {lo}..{hi}");
                assert_eq!(*preview.get_pixel(panel + 1, 5), PREVIEW_BACKGROUND);
            }
        }
        let empty = HeightField::square(Grid::filled(0, 0, 0.0), 0.01);
        let none = Grid::filled(0, 0, [0.0f32; 3]);
        assert!(
            render_preview(&empty, &none, &none).width() > 0,
            "no panic on empty maps"
        );
    }

    /// The stated length of a scale-bar label (`2 mm`, `500 µm`) in mm.
    fn stated_mm(label: &str) -> f64 {
        let (value, unit) = label.split_once(' ').expect("value and unit");
        let value: f64 = value.parse().expect("a number");
        match unit {
            "mm" => value,
            "µm" => value / 1e3,
            other => panic!("unit {other}"),
        }
    }

    /// A ramp label (`−12.3 µm`, `+1.25 mm`) in mm.
    fn stated_height_mm(label: &str) -> f64 {
        let (value, unit) = label.split_once(' ').expect("value and unit");
        let value: f64 = value.replace('\u{2212}', "-").parse().expect("a number");
        match unit {
            "mm" => value,
            "µm" => value / 1e3,
            other => panic!("unit {other}"),
        }
    }

    #[test]
    fn the_scale_bar_is_as_long_as_it_says() {
        // Shown 1:1, shrunk, enlarged; fine and coarse pixels (bars in µm and in mm).
        for (w, h, pixel_mm) in [
            (640, 480, 0.015),
            (1600, 1200, 0.004),
            (100, 80, 0.25),
            (3, 2, 1.0),
            (2592, 1944, 0.0025),
        ] {
            let (mut height, albedo, normals) = test_scan(w, h);
            height.pixel_size_mm = pixel_mm;
            let (preview, labels) = render(&height, &albedo, &normals);
            // The panels' pixel in mm, from the image: the field's width over a panel's.
            let panel = (preview.width() - 2 * PANEL_GAP) / 3;
            let panel_mm = w as f64 * pixel_mm / panel as f64;
            // The bar: the pure white run in the legend strip.
            let strip = preview.height() - LEGEND_HEIGHT;
            let white = |x: u32, y: u32| preview.get_pixel(x, y).0 == BAR_COLOUR;
            let rows: Vec<u32> = (strip..preview.height())
                .filter(|&y| (0..preview.width()).any(|x| white(x, y)))
                .collect();
            assert_eq!(
                rows.len() as u32,
                BAR_THICKNESS,
                "{w}×{h}: bar rows {rows:?}"
            );
            let runs: Vec<u32> = rows
                .iter()
                .map(|&y| (0..preview.width()).filter(|&x| white(x, y)).count() as u32)
                .collect();
            let first = (0..preview.width()).find(|&x| white(x, rows[0])).unwrap();
            let length = runs[0];
            assert!(runs.iter().all(|&r| r == length), "{w}×{h}: a solid bar");
            assert!(
                (first..first + length).all(|x| white(x, rows[0])),
                "{w}×{h}: one run"
            );
            let stated = stated_mm(&labels[0].text);
            assert!(
                (length as f64 - stated / panel_mm).abs() <= 0.5,
                "{w}×{h}: {length} px for {} at {panel_mm} mm/px",
                labels[0].text
            );
            // A round length, about a fifth of the panel (at most, and not under a tenth).
            let mantissa = stated / 10f64.powf(stated.log10().floor());
            assert!(
                [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-9),
                "{stated}"
            );
            let share = stated / (panel as f64 * panel_mm);
            assert!((0.08..=0.2 + 1e-9).contains(&share), "{w}×{h}: {share}");
            // The label is drawn right of the bar.
            let (lx, ly) = labels[0].at;
            let inked = (ly as u32..(ly as u32 + 14).min(preview.height()))
                .flat_map(|y| (lx as u32..lx as u32 + 20).map(move |x| (x, y)))
                .filter(|&(x, y)| preview.get_pixel(x, y) != &PREVIEW_BACKGROUND)
                .count();
            assert!(
                inked > 10,
                "{w}×{h}: the label `{}` is drawn",
                labels[0].text
            );
        }
    }

    #[test]
    fn the_height_legend_states_the_ends_of_the_tint() {
        let (height, albedo, normals) = test_scan(640, 480);
        let (preview, labels) = render(&height, &albedo, &normals);
        // The 2nd and 98th percentiles of the heights, computed here.
        let mut sorted: Vec<f64> = height
            .heights_mm
            .as_slice()
            .iter()
            .map(|&z| z as f64)
            .collect();
        sorted.sort_by(f64::total_cmp);
        let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
        let (low, high) = (
            stated_height_mm(&labels[1].text),
            stated_height_mm(&labels[2].text),
        );
        for (stated, truth) in [(low, at(0.02)), (high, at(0.98))] {
            // Three significant digits.
            assert!(
                (stated - truth).abs() <= 5e-3 * truth.abs(),
                "{stated} mm stated, {truth} mm"
            );
        }
        assert!(low < 0.0 && high > 0.0, "{low} {high}");
        assert!(labels[1].text.starts_with('\u{2212}') && labels[2].text.starts_with('+'));
        // The ramp runs from the low tint (blue) to the high one (amber), left to right.
        let y = preview.height() - LEGEND_HEIGHT + RAMP_TOP + RAMP_THICKNESS / 2;
        let (x0, x1) = (labels[1].at.0 as u32, labels[2].at.0 as u32);
        let (left, right) = (preview.get_pixel(x0, y).0, preview.get_pixel(x1, y).0);
        assert!(
            left[2] > left[0] && right[0] > right[2],
            "{left:?} → {right:?}"
        );
    }

    #[test]
    fn labels_read_as_their_values() {
        let bar = |mantissa, exponent| ScaleBar { mantissa, exponent }.to_string();
        assert_eq!(bar(2, 0), "2 mm");
        assert_eq!(bar(1, 1), "10 mm");
        assert_eq!(bar(5, -1), "500 µm");
        assert_eq!(bar(2, -3), "2 µm");
        assert_eq!(bar(5, -5), "0.05 µm");
        assert_eq!(
            scale_bar(1.92),
            ScaleBar {
                mantissa: 1,
                exponent: 0
            }
        );
        assert_eq!(
            scale_bar(2.0),
            ScaleBar {
                mantissa: 2,
                exponent: 0
            }
        );
        assert_eq!(
            scale_bar(0.049),
            ScaleBar {
                mantissa: 2,
                exponent: -2
            }
        );
        assert_eq!(
            scale_bar(730.0),
            ScaleBar {
                mantissa: 5,
                exponent: 2
            }
        );
        assert_eq!(height_label(-0.012_34), "\u{2212}12.3 µm");
        assert_eq!(height_label(0.000_123_4), "+0.123 µm");
        assert_eq!(height_label(1.254), "+1.25 mm");
        assert_eq!(height_label(0.0), "0 µm");
        assert_eq!(height_label(-0.2), "\u{2212}200 µm");
    }
}
