//! Light calibration from a chrome (mirror) ball.
//!
//! Computes the distant-light directions of a capture from images of a mirror sphere taken
//! under the same lights — the standard chrome-sphere method of the photometric-stereo
//! literature (e.g. Woodham 1980; the UW CSE455 photometric-stereo project; Ackermann &
//! Goesele's survey, 2015). The camera is taken as orthographic, so the view direction is
//! v = (0, 0, 1) everywhere:
//!
//! 1. The ball's silhouette is fitted with a circle (centre, radius) to sub-pixel accuracy
//!    ([`fit_circle`]): sub-pixel boundary points, an algebraic (Kåsa) least-squares fit, then a
//!    geometric Gauss–Newton refinement with iterative 3·MAD outlier rejection.
//! 2. In each image the specular highlight is located as the intensity-weighted centroid of the
//!    single bright blob inside the disk ([`find_highlight`]).
//! 3. The sphere normal there is n = ((px − cx)/r, −(py − cy)/r, √(1 − nx² − ny²)) (y up), and by
//!    the law of reflection the light is l = 2(n·v)n − v ([`light_from_highlight`]).
//!
//! Near-field LED positions ([`calibrate_ring`]): with the LEDs ~20 mm from the sample, each
//! LED's direction changes across the field, so a direction per LED is not enough. A ball of
//! known diameter D resting on the sample plane, photographed at two or more places in the
//! field, gives per LED one reflected ray per place: from the highlight's point on the sphere
//! `P = C + (D/2)·n` (centre `C` at height D/2 above the plane, in mm from the pixel size)
//! along `l = 2(n·v)n − v`. The LED is the least-squares intersection of its rays, the point
//! `X` minimising `Σᵢ |(I − lᵢlᵢᵀ)(X − Pᵢ)|²`, i.e. `(Σᵢ Aᵢ) X = Σᵢ Aᵢ Pᵢ` with
//! `Aᵢ = I − lᵢlᵢᵀ`. The highlight gives no brightness, so calibrated LEDs get intensity 1; the
//! flat field ([`crate::flatfield`]) carries their brightness differences.
//!
//! Frame as everywhere in the crate: x = image columns (right), y = image up, z toward the
//! camera. Pixel coordinates are continuous: pixel (column, row) covers
//! [column, column + 1) × [row, row + 1), its centre is at (column + 0.5, row + 0.5), row downward.

use std::collections::VecDeque;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use crate::capture::{luminance, Frame, Samples};
use crate::error::{Error, Result};
use crate::robust::inlier_band;

/// A circle in continuous pixel coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Centre (column, row), continuous pixel coordinates (row downward).
    pub centre_px: [f64; 2],
    /// Radius, pixels.
    pub radius_px: f64,
}

/// What the ball's silhouette is taken from.
#[derive(Debug, Clone, Copy)]
pub enum Silhouette<'a> {
    /// A mask of the ball, 0 outside and 255 inside (anti-aliased values are fine).
    Mask(&'a [u8]),
    /// A grey image in which the ball is brighter than the background — typically the
    /// per-pixel maximum over all calibration images, where some light brightens every part
    /// of the ball's rim (or the negated minimum, for a dark ball on a lit sample).
    Grey(&'a [f32]),
}

/// How far inside and outside an edge its local levels are sampled, pixels.
const LOCAL_LEVEL_PX: isize = 2;

/// Components smaller than this are not a ball (pixels).
const MIN_BALL_AREA_PX: usize = 200;

/// Fits the ball's silhouette with a circle.
///
/// The foreground is the mask (threshold 127.5) or, for a grey image, the pixels above Otsu's
/// threshold; the largest 4-connected component (holes filled) is the ball. Boundary points
/// are placed where the intensity crosses the threshold, linearly interpolated between the
/// centres of neighbouring inside/outside pixels (for a binary mask: the pixel edge). For a
/// grey image the crossing level is the mean of Otsu's two class means, which is where the
/// gradient magnitude of a symmetrically blurred step peaks. The points are fitted by
/// [`fit_circle_points`].
///
/// Errors (as messages): wrong input length, no ball (no compact component of reasonable
/// size), the ball cut by the image border (circle more than 1 px beyond the image).
pub fn fit_circle(
    silhouette: Silhouette<'_>,
    width: usize,
    height: usize,
) -> Result<Circle, String> {
    let n = width * height;
    let (values, threshold): (Vec<f32>, f32) = match silhouette {
        Silhouette::Mask(mask) => {
            if mask.len() != n {
                return Err(format!(
                    "mask holds {} pixels, not {width}×{height}",
                    mask.len()
                ));
            }
            (mask.iter().map(|&m| f32::from(m)).collect(), 127.5)
        }
        Silhouette::Grey(image) => {
            if image.len() != n {
                return Err(format!(
                    "image holds {} pixels, not {width}×{height}",
                    image.len()
                ));
            }
            let threshold = otsu_level(image)
                .ok_or_else(|| "no ball found: the image is uniform".to_string())?;
            (image.to_vec(), threshold)
        }
    };
    let on: Vec<bool> = values.iter().map(|&v| v > threshold).collect();
    let (labels, sizes) = components(&on, width, height, false);
    let (ball, &area) = sizes
        .iter()
        .enumerate()
        .max_by_key(|&(_, s)| *s)
        .ok_or_else(|| "no ball found: nothing is brighter than the background".to_string())?;
    if area < MIN_BALL_AREA_PX {
        return Err(format!(
            "no ball found: the largest bright region has {area} pixels (at least {MIN_BALL_AREA_PX} needed)"
        ));
    }
    let inside = fill_holes(
        &labels
            .iter()
            .map(|&l| l == ball as u32 + 1)
            .collect::<Vec<_>>(),
        width,
        height,
    );
    let area = inside.iter().filter(|&&b| b).count();

    let mut points = Vec::new();
    // Pixel `(col, row)` inside, its neighbour at `(col + dc, row + dr)` outside.
    let mut crossing = |col: usize, row: usize, dc: isize, dr: isize| {
        let at = |steps: isize| -> Option<usize> {
            let c = col.checked_add_signed(dc * steps).filter(|&c| c < width)?;
            let r = row.checked_add_signed(dr * steps).filter(|&r| r < height)?;
            Some(r * width + c)
        };
        let (Some(a), Some(b)) = (at(0), at(1)) else {
            return;
        };
        let (va, vb) = (values[a], values[b]);
        // Skip pairs whose outside pixel is bright (another region).
        if vb > threshold || va <= vb {
            return;
        }
        // The edge is where the profile crosses halfway between the levels just inside and
        // just outside it: on a textured or unevenly lit background one global level would
        // move the edge with the local background brightness.
        let inner = at(-LOCAL_LEVEL_PX)
            .filter(|&i| inside[i])
            .map_or(va, |i| values[i]);
        let outer = at(1 + LOCAL_LEVEL_PX)
            .filter(|&i| !inside[i])
            .map_or(vb, |i| values[i]);
        let level = if inner > threshold && outer <= threshold {
            0.5 * (inner + outer)
        } else {
            threshold
        };
        let t = f64::from((va - level) / (va - vb)).clamp(0.0, 1.0);
        let (x, y) = (col as f64 + 0.5, row as f64 + 0.5);
        points.push([x + t * dc as f64, y + t * dr as f64]);
    };
    for row in 0..height {
        for col in 0..width {
            let i = row * width + col;
            if col + 1 < width && inside[i] != inside[i + 1] {
                if inside[i] {
                    crossing(col, row, 1, 0)
                } else {
                    crossing(col + 1, row, -1, 0)
                }
            }
            if row + 1 < height && inside[i] != inside[i + width] {
                if inside[i] {
                    crossing(col, row, 0, 1)
                } else {
                    crossing(col, row + 1, 0, -1)
                }
            }
        }
    }
    let (circle, rms_px) = fit_circle_points(&points)
        .ok_or_else(|| "no ball found: the bright region's outline is not a circle".to_string())?;
    // A ball's outline fits its circle to a fraction of a pixel; noise blobs are ragged.
    if rms_px > (0.03 * circle.radius_px).max(1.5) {
        return Err(format!(
            "no ball found: the outline of the largest bright region ({area} pixels) is not a \
             circle (RMS distance {rms_px:.1} px from the best circle)"
        ));
    }
    let [cx, cy] = circle.centre_px;
    let r = circle.radius_px;
    let beyond = [
        r - cx,
        cx + r - width as f64,
        r - cy,
        cy + r - height as f64,
    ]
    .into_iter()
    .fold(f64::MIN, f64::max);
    if beyond > 1.0 {
        return Err(format!(
            "ball cut by the image border: the fitted circle (centre ({cx:.1}, {cy:.1}) px, radius \
             {r:.1} px) extends {beyond:.1} px beyond the {width}×{height} image"
        ));
    }
    // A ball fills its circle (a ring or a crescent does not).
    let fill = area as f64 / (std::f64::consts::PI * r * r);
    if !(0.85..=1.15).contains(&fill) {
        return Err(format!(
            "no ball found: the largest bright region ({area} pixels) fills {:.0} % of its \
             circle, not a disk",
            100.0 * fill
        ));
    }
    Ok(circle)
}

/// Least-squares circle through boundary points: algebraic (Kåsa) fit for a start, then
/// Gauss–Newton on the geometric distances, dropping points whose residual exceeds 3 robust
/// standard deviations (1.4826·MAD, at least 0.05 px) until the inlier set is stable.
/// Returns the circle and the RMS distance of the kept points from it (pixels); `None` for
/// fewer than 3 points or a degenerate configuration.
pub fn fit_circle_points(points: &[[f64; 2]]) -> Option<(Circle, f64)> {
    if points.len() < 3 {
        return None;
    }
    let mut keep = vec![true; points.len()];
    let mut circle = kasa(points, &keep)?;
    for _ in 0..10 {
        circle = gauss_newton(points, &keep, circle)?;
        let residuals: Vec<f64> = points.iter().map(|p| distance(p, &circle)).collect();
        let (median, band) = inlier_band(&residuals, &keep);
        let limit = band.max(0.05);
        let next: Vec<bool> = residuals
            .iter()
            .map(|d| (d - median).abs() <= limit)
            .collect();
        if next.iter().filter(|&&k| k).count() < 3 {
            return None;
        }
        if next == keep {
            break;
        }
        keep = next;
    }
    let (sum, count) = points
        .iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .fold((0.0, 0usize), |(s, n), (p, _)| {
            (s + distance(p, &circle).powi(2), n + 1)
        });
    Some((circle, (sum / count as f64).sqrt()))
}

fn distance(p: &[f64; 2], c: &Circle) -> f64 {
    (p[0] - c.centre_px[0]).hypot(p[1] - c.centre_px[1]) - c.radius_px
}

/// Kåsa fit: minimises Σ(x² + y² + Dx + Ey + F)², linear; coordinates centred for conditioning.
fn kasa(points: &[[f64; 2]], keep: &[bool]) -> Option<Circle> {
    let used = || points.iter().zip(keep).filter(|(_, &k)| k).map(|(p, _)| p);
    let count = used().count() as f64;
    let mx = used().map(|p| p[0]).sum::<f64>() / count;
    let my = used().map(|p| p[1]).sum::<f64>() / count;
    let mut a = Matrix3::zeros();
    let mut b = Vector3::zeros();
    for p in used() {
        let (x, y) = (p[0] - mx, p[1] - my);
        let row = Vector3::new(x, y, 1.0);
        a += row * row.transpose();
        b -= row * (x * x + y * y);
    }
    let s = a.lu().solve(&b)?;
    let (cx, cy) = (-s[0] / 2.0, -s[1] / 2.0);
    let r2 = cx * cx + cy * cy - s[2];
    (r2 > 0.0).then(|| Circle {
        centre_px: [cx + mx, cy + my],
        radius_px: r2.sqrt(),
    })
}

/// Gauss–Newton on the geometric residuals |p − c| − r.
fn gauss_newton(points: &[[f64; 2]], keep: &[bool], start: Circle) -> Option<Circle> {
    let mut c = start;
    for _ in 0..50 {
        let mut jtj = Matrix3::zeros();
        let mut jtr = Vector3::zeros();
        for (p, _) in points.iter().zip(keep).filter(|(_, &k)| k) {
            let (dx, dy) = (p[0] - c.centre_px[0], p[1] - c.centre_px[1]);
            let rho = dx.hypot(dy).max(1e-12);
            let j = Vector3::new(-dx / rho, -dy / rho, -1.0);
            let res = rho - c.radius_px;
            jtj += j * j.transpose();
            jtr += j * res;
        }
        let step = jtj.lu().solve(&(-jtr))?;
        c.centre_px[0] += step[0];
        c.centre_px[1] += step[1];
        c.radius_px += step[2];
        if c.radius_px.is_nan() || c.radius_px <= 0.0 {
            return None;
        }
        if step.norm() < 1e-9 {
            break;
        }
    }
    Some(c)
}

/// The level that best separates the values into two classes (Otsu 1979, 256 bins), returned
/// as the mean of the two class means (the edge's mid-level); `None` for a uniform image.
fn otsu_level(values: &[f32]) -> Option<f32> {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
    if hi <= lo {
        return None;
    }
    const BINS: usize = 256;
    let scale = (BINS as f32 - 1.0) / (hi - lo);
    let mut count = [0f64; BINS];
    let mut sum = [0f64; BINS];
    for &v in values.iter().filter(|v| v.is_finite()) {
        let bin = ((v - lo) * scale) as usize;
        count[bin.min(BINS - 1)] += 1.0;
        sum[bin.min(BINS - 1)] += f64::from(v);
    }
    let (total_n, total_s) = (count.iter().sum::<f64>(), sum.iter().sum::<f64>());
    let (mut n0, mut s0) = (0.0, 0.0);
    let mut best = (f64::MIN, 0.0);
    for k in 0..BINS - 1 {
        n0 += count[k];
        s0 += sum[k];
        let n1 = total_n - n0;
        if n0 == 0.0 || n1 == 0.0 {
            continue;
        }
        let (m0, m1) = (s0 / n0, (total_s - s0) / n1);
        let between = n0 * n1 * (m1 - m0) * (m1 - m0);
        if between > best.0 {
            best = (between, 0.5 * (m0 + m1));
        }
    }
    Some(best.1 as f32)
}

/// Connected components of `on` (4- or 8-connected): labels (0 = off, k + 1 = component k)
/// and component sizes.
fn components(on: &[bool], width: usize, height: usize, eight: bool) -> (Vec<u32>, Vec<usize>) {
    let mut labels = vec![0u32; on.len()];
    let mut sizes = Vec::new();
    let mut queue = VecDeque::new();
    for start in 0..on.len() {
        if !on[start] || labels[start] != 0 {
            continue;
        }
        let label = sizes.len() as u32 + 1;
        labels[start] = label;
        queue.push_back(start);
        let mut size = 0;
        while let Some(i) = queue.pop_front() {
            size += 1;
            let (c, r) = ((i % width) as isize, (i / width) as isize);
            for dr in -1..=1isize {
                for dc in -1..=1isize {
                    if (dr == 0 && dc == 0) || (!eight && dr != 0 && dc != 0) {
                        continue;
                    }
                    let (nc, nr) = (c + dc, r + dr);
                    if nc < 0 || nr < 0 || nc >= width as isize || nr >= height as isize {
                        continue;
                    }
                    let j = nr as usize * width + nc as usize;
                    if on[j] && labels[j] == 0 {
                        labels[j] = label;
                        queue.push_back(j);
                    }
                }
            }
        }
        sizes.push(size);
    }
    (labels, sizes)
}

/// `region` with every background component that does not touch the image border added.
fn fill_holes(region: &[bool], width: usize, height: usize) -> Vec<bool> {
    let off: Vec<bool> = region.iter().map(|&b| !b).collect();
    let (labels, sizes) = components(&off, width, height, false);
    let mut touches = vec![false; sizes.len() + 1];
    for row in 0..height {
        for col in 0..width {
            if row == 0 || col == 0 || row + 1 == height || col + 1 == width {
                touches[labels[row * width + col] as usize] = true;
            }
        }
    }
    region
        .iter()
        .zip(&labels)
        .map(|(&b, &l)| b || !touches[l as usize])
        .collect()
}

/// Blobs with fewer pixels than this, or less than this fraction of the brightest blob's
/// weight, are noise rather than a second highlight.
const MIN_BLOB_PX: usize = 3;
const MIN_BLOB_WEIGHT_FRACTION: f64 = 0.05;
/// Highlight threshold, relative to the brightest pixel in the disk.
const HIGHLIGHT_LEVEL: f32 = 0.9;

/// A highlight: its centroid and its spread.
#[derive(Debug, Clone, Copy)]
struct Highlight {
    centre_px: [f64; 2],
    /// RMS weighted distance of the blob's pixels from the centroid, pixels.
    spread_px: f64,
}

/// Sub-pixel position (column, row; continuous pixel coordinates) of the specular highlight
/// inside `circle`: the pixels of the disk above 0.9 × its maximum, grouped into 8-connected
/// blobs; exactly one significant blob (≥ 3 pixels and ≥ 5 % of the strongest blob's weight)
/// must exist, and its centroid weighted by (intensity − threshold) is returned, which makes
/// the result independent of the threshold's exact level at the blob's fringe.
///
/// Errors: no highlight (dark disk), several highlights, or a disk saturated almost
/// everywhere (more than half of it above the threshold).
pub fn find_highlight(
    image: &[f32],
    width: usize,
    height: usize,
    circle: &Circle,
) -> Result<[f64; 2], String> {
    highlight(image, width, height, circle).map(|h| h.centre_px)
}

fn highlight(
    image: &[f32],
    width: usize,
    height: usize,
    circle: &Circle,
) -> Result<Highlight, String> {
    if image.len() != width * height {
        return Err(format!(
            "holds {} pixels, not {width}×{height}",
            image.len()
        ));
    }
    let [cx, cy] = circle.centre_px;
    let r = circle.radius_px;
    // Stay a pixel inside the rim, where the silhouette edge blends with the background.
    let rim = (r - 1.0).max(0.0);
    let disk: Vec<bool> = (0..width * height)
        .map(|i| {
            let (x, y) = ((i % width) as f64 + 0.5, (i / width) as f64 + 0.5);
            (x - cx).hypot(y - cy) < rim
        })
        .collect();
    let disk_pixels = disk.iter().filter(|&&d| d).count();
    let max = image
        .iter()
        .zip(&disk)
        .filter(|(v, &d)| d && v.is_finite())
        .map(|(&v, _)| v)
        .fold(f32::MIN, f32::max);
    if disk_pixels == 0 || max <= 0.0 {
        return Err("no highlight: the ball is dark".into());
    }
    let threshold = HIGHLIGHT_LEVEL * max;
    let on: Vec<bool> = image
        .iter()
        .zip(&disk)
        .map(|(&v, &d)| d && v >= threshold)
        .collect();
    let bright = on.iter().filter(|&&b| b).count();
    if bright * 2 > disk_pixels {
        return Err(format!(
            "saturated: {:.0} % of the ball is within 10 % of its brightest value, no highlight can be located",
            100.0 * bright as f64 / disk_pixels as f64
        ));
    }
    let (labels, sizes) = components(&on, width, height, true);
    // Weight of each blob: Σ (v − threshold), with a floor so flat saturated blobs count.
    let floor = 1e-3 * max.max(f32::MIN_POSITIVE);
    let mut blobs = vec![(0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64); sizes.len()];
    for (i, &l) in labels.iter().enumerate() {
        if l == 0 {
            continue;
        }
        let w = f64::from((image[i] - threshold).max(0.0) + floor);
        let (x, y) = ((i % width) as f64 + 0.5, (i / width) as f64 + 0.5);
        let b = &mut blobs[l as usize - 1];
        b.0 += w;
        b.1 += w * x;
        b.2 += w * y;
        b.3 += w * x * x;
        b.4 += w * y * y;
    }
    let strongest = blobs.iter().map(|b| b.0).fold(0.0, f64::max);
    let significant: Vec<usize> = (0..sizes.len())
        .filter(|&k| sizes[k] >= MIN_BLOB_PX && blobs[k].0 >= MIN_BLOB_WEIGHT_FRACTION * strongest)
        .collect();
    match significant.as_slice() {
        [] => Err("no highlight: no bright blob of at least 3 pixels on the ball".into()),
        [k] => {
            let (w, sx, sy, sxx, syy) = blobs[*k];
            let (mx, my) = (sx / w, sy / w);
            let variance = (sxx / w - mx * mx) + (syy / w - my * my);
            let centre_px = fringe_centroid(image, width, height, &disk, &labels, *k as u32 + 1)
                .unwrap_or([mx, my]);
            Ok(Highlight {
                centre_px,
                spread_px: variance.max(0.0).sqrt(),
            })
        }
        many => Err(format!(
            "{} highlights on the ball (one expected): is more than one light on?",
            many.len()
        )),
    }
}

/// Pixels around a highlight blob that still carry its anti-aliased fringe.
const FRINGE_MARGIN_PX: usize = 3;

/// Centroid of blob `label` including its fringe: over the blob's bounding box grown by
/// [`FRINGE_MARGIN_PX`] (inside the disk), weighted by the intensity above the window border's
/// median. A small highlight has few pixels above the blob threshold, and their centroid alone
/// moves in steps; the fringe's partial coverage locates it to a fraction of a pixel.
fn fringe_centroid(
    image: &[f32],
    width: usize,
    height: usize,
    disk: &[bool],
    labels: &[u32],
    label: u32,
) -> Option<[f64; 2]> {
    let (mut c0, mut r0, mut c1, mut r1) = (usize::MAX, usize::MAX, 0, 0);
    for (i, _) in labels.iter().enumerate().filter(|(_, &l)| l == label) {
        let (c, r) = (i % width, i / width);
        (c0, r0, c1, r1) = (c0.min(c), r0.min(r), c1.max(c), r1.max(r));
    }
    let c0 = c0.saturating_sub(FRINGE_MARGIN_PX);
    let r0 = r0.saturating_sub(FRINGE_MARGIN_PX);
    let c1 = (c1 + FRINGE_MARGIN_PX).min(width - 1);
    let r1 = (r1 + FRINGE_MARGIN_PX).min(height - 1);
    let mut border: Vec<f64> = Vec::new();
    for r in r0..=r1 {
        for c in c0..=c1 {
            let i = r * width + c;
            if disk[i] && (r == r0 || r == r1 || c == c0 || c == c1) {
                border.push(f64::from(image[i]));
            }
        }
    }
    let base = crate::robust::median(&mut border);
    if base.is_nan() {
        return None;
    }
    let (mut w, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for r in r0..=r1 {
        for c in c0..=c1 {
            let i = r * width + c;
            let v = f64::from(image[i]) - base;
            if disk[i] && v > 0.0 {
                w += v;
                sx += v * (c as f64 + 0.5);
                sy += v * (r as f64 + 0.5);
            }
        }
    }
    (w > 0.0).then(|| [sx / w, sy / w])
}

/// Direction (unit, surface to light) of the distant light whose highlight on the mirror ball
/// `circle` is at `highlight_px` (column, row; continuous pixel coordinates): the sphere normal
/// there reflects the view direction v = (0, 0, 1) into l = 2(n·v)n − v. Points beyond the rim
/// are projected onto it (a grazing light from behind the ball's silhouette).
pub fn light_from_highlight(circle: &Circle, highlight_px: [f64; 2]) -> Vector3<f64> {
    let r = circle.radius_px;
    let mut nx = (highlight_px[0] - circle.centre_px[0]) / r;
    let mut ny = -(highlight_px[1] - circle.centre_px[1]) / r;
    let rho2 = nx * nx + ny * ny;
    if rho2 > 1.0 {
        let rho = rho2.sqrt();
        nx /= rho;
        ny /= rho;
    }
    let nz = (1.0 - nx * nx - ny * ny).max(0.0).sqrt();
    let n = Vector3::new(nx, ny, nz);
    (2.0 * nz * n - Vector3::z()).normalize()
}

/// The result of [`calibrate_lights`].
#[derive(Debug, Clone, PartialEq)]
pub struct LightCalibration {
    /// Width and height of the calibration images, pixels.
    pub image_size_px: (usize, usize),
    /// The ball's silhouette.
    pub circle: Circle,
    /// Highlight centroid per image (column, row; continuous pixel coordinates).
    pub highlights_px: Vec<[f64; 2]>,
    /// Unit light direction per image (surface to light).
    pub directions: Vec<[f64; 3]>,
    /// Per image, 1 − s / (0.05 r), clamped to [0, 1], with s the RMS spread of the highlight
    /// blob (pixels) and r the ball radius: a compact highlight (a small, distant light)
    /// locates its direction well; one spread over 5 % of the radius gets 0.
    pub confidence: Vec<f64>,
}

/// Calibrates distant lights from images of a chrome ball, one image per light, all
/// `width × height` grey linear samples. The ball's circle comes from `mask` (0/255) when
/// given, otherwise from the per-pixel maximum of the images (see [`fit_circle`]); then each
/// image's highlight gives its light ([`find_highlight`], [`light_from_highlight`]).
///
/// Errors: fewer than 3 images; an image or the mask of the wrong length; no ball, or a ball
/// cut by the border; an image with no, several, or a saturated highlight (named).
pub fn calibrate_lights(
    images: &[(String, Vec<f32>)],
    width: usize,
    height: usize,
    mask: Option<&[u8]>,
) -> Result<LightCalibration> {
    if images.len() < 3 {
        return Err(Error::parameter(
            "images",
            format!(
                "{} chrome-ball image(s) given; at least 3 lights are needed",
                images.len()
            ),
        ));
    }
    for (name, samples) in images {
        if samples.len() != width * height {
            return Err(Error::Image {
                path: name.into(),
                message: format!("holds {} grey samples, not {width}×{height}", samples.len()),
            });
        }
    }
    let circle = match mask {
        Some(mask) => fit_circle(Silhouette::Mask(mask), width, height)
            .map_err(|m| Error::parameter("mask", m))?,
        None => {
            let (mut max, mut min) = (
                vec![f32::MIN; width * height],
                vec![f32::MAX; width * height],
            );
            for (_, samples) in images {
                for ((high, low), &v) in max.iter_mut().zip(min.iter_mut()).zip(samples) {
                    *high = high.max(v);
                    *low = low.min(v);
                }
            }
            // A ball on a dark background is brightest in the maximum image; a mirror ball that
            // reflects dark surroundings on a lit sample is darkest in the minimum image, where
            // no highlight remains.
            let darkness: Vec<f32> = min.iter().map(|v| -v).collect();
            fit_circle(Silhouette::Grey(&max), width, height)
                .or_else(|bright| {
                    fit_circle(Silhouette::Grey(&darkness), width, height).map_err(|dark| {
                        format!("{bright}; as a dark ball on a lighter background (minimum image): {dark}")
                    })
                })
                .map_err(|message| Error::Image {
                    path: format!(
                        "maximum of {} … {}",
                        images[0].0,
                        images[images.len() - 1].0
                    )
                    .into(),
                    message,
                })?
        }
    };
    let mut calibration = LightCalibration {
        image_size_px: (width, height),
        circle,
        highlights_px: Vec::with_capacity(images.len()),
        directions: Vec::with_capacity(images.len()),
        confidence: Vec::with_capacity(images.len()),
    };
    for (name, samples) in images {
        let h = highlight(samples, width, height, &circle).map_err(|message| Error::Image {
            path: name.into(),
            message,
        })?;
        let l = light_from_highlight(&circle, h.centre_px);
        calibration.highlights_px.push(h.centre_px);
        calibration.directions.push([l.x, l.y, l.z]);
        calibration
            .confidence
            .push((1.0 - h.spread_px / (0.05 * circle.radius_px)).clamp(0.0, 1.0));
    }
    Ok(calibration)
}

/// The `format` of `calibration.json`.
pub const CALIBRATION_FORMAT: &str = "microtexture-calibration/1";

/// Calibrates the lights from a folder of chrome-ball images: every PNG, TIFF or JPEG file in
/// `dir` except the mask (and files whose name contains `mask` or `dark`), in natural order
/// (`ball.2.png` before `ball.10.png`), one image per light. Returns the image names and the
/// calibration; all images must have one size, and the mask the same size.
pub fn calibrate_lights_in_folder(
    dir: &Path,
    mask: Option<&Path>,
) -> Result<(Vec<String>, LightCalibration)> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mask_name = mask.and_then(|m| m.file_name()).map(|n| n.to_os_string());
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let extension = Path::new(&name)
            .extension()
            .map(|e| e.to_string_lossy().to_lowercase());
        let is_image = matches!(
            extension.as_deref(),
            Some("png" | "tif" | "tiff" | "jpg" | "jpeg")
        );
        let lower = name.to_lowercase();
        let not_a_light = lower.contains("mask")
            || lower.contains("dark")
            || Some(entry.file_name()) == mask_name;
        if is_image && !not_a_light && entry.path().is_file() {
            names.push(name);
        }
    }
    names.sort_by_key(|n| natural_key(n));
    let mut images = Vec::with_capacity(names.len());
    let mut size = None;
    for name in &names {
        let path = dir.join(name);
        let (w, h, grey) = read_grey(&path)?;
        match size {
            None => size = Some((w, h)),
            Some((sw, sh)) if (sw, sh) != (w, h) => {
                return Err(Error::Image {
                    path,
                    message: format!(
                        "is {w}×{h} pixels, but {} is {sw}×{sh}: all images must have one size",
                        names[0]
                    ),
                })
            }
            Some(_) => {}
        }
        images.push((name.clone(), grey));
    }
    let Some((width, height)) = size else {
        return Err(Error::Image {
            path: dir.to_owned(),
            message: "holds no PNG, TIFF or JPEG images of the chrome ball".into(),
        });
    };
    let mask_values = match mask {
        None => None,
        Some(path) => {
            let (w, h, grey) = read_grey(path)?;
            if (w, h) != (width, height) {
                return Err(Error::Image {
                    path: path.to_owned(),
                    message: format!("is {w}×{h} pixels, but the images are {width}×{height}"),
                });
            }
            Some(
                grey.iter()
                    .map(|&v| if v >= 0.5 { 255u8 } else { 0 })
                    .collect::<Vec<u8>>(),
            )
        }
    };
    let calibration = calibrate_lights(&images, width, height, mask_values.as_deref())?;
    Ok((names, calibration))
}

/// Orders names with embedded numbers numerically: `a2` < `a10`.
fn natural_key(name: &str) -> Vec<(u64, String)> {
    let mut key = Vec::new();
    let mut rest = name;
    while !rest.is_empty() {
        let digits = rest
            .find(|c: char| !c.is_ascii_digit())
            .unwrap_or(rest.len());
        if digits > 0 {
            key.push((rest[..digits].parse().unwrap_or(u64::MAX), String::new()));
            rest = &rest[digits..];
        } else {
            let text = rest
                .find(|c: char| c.is_ascii_digit())
                .unwrap_or(rest.len());
            key.push((0, rest[..text].to_string()));
            rest = &rest[text..];
        }
    }
    key
}

impl LightCalibration {
    /// `calibration.json`: the `lights` array ready for `capture.json` (image names as given),
    /// and the circle, highlights and confidence per light behind it.
    pub fn to_json(&self, images: &[String]) -> serde_json::Value {
        let lights: Vec<serde_json::Value> = images
            .iter()
            .zip(&self.directions)
            .map(|(image, direction)| serde_json::json!({"image": image, "direction": direction}))
            .collect();
        let per_light: Vec<serde_json::Value> = images
            .iter()
            .zip(&self.highlights_px)
            .zip(&self.confidence)
            .map(|((image, highlight), confidence)| {
                serde_json::json!({"image": image, "highlight_px": highlight, "confidence": confidence})
            })
            .collect();
        serde_json::json!({
            "format": CALIBRATION_FORMAT,
            "method": "chrome ball, orthographic, law of reflection",
            "circle": {"centre_px": self.circle.centre_px, "radius_px": self.circle.radius_px},
            "lights": lights,
            "highlights": per_light,
        })
    }
}

/// Smallest eigenvalue of `Σ Aᵢ` (in units of rays) below which an LED's rays count as parallel.
const MIN_RAY_SPREAD: f64 = 1e-4;
/// How far the silhouette radius may differ from the stated ball diameter (relative).
const BALL_SIZE_TOLERANCE: f64 = 0.1;

/// The result of [`calibrate_ring`].
#[derive(Debug, Clone, PartialEq)]
pub struct RingCalibration {
    /// LED positions in mm (x, y in the sample plane from the optical axis, z above it).
    pub positions_mm: Vec<[f64; 3]>,
    /// Per LED, the RMS distance of the position from its reflected rays, mm.
    pub ray_rms_mm: Vec<f64>,
    /// Per LED, the largest angle between two of its rays, degrees: the wider, the better the
    /// distance to the LED is determined.
    pub ray_spread_deg: Vec<f64>,
    /// Per ball capture, the ball's centre in mm.
    pub ball_centres_mm: Vec<[f64; 3]>,
}

/// Triangulates each LED from chrome-ball calibrations of the same LEDs (image k of every
/// capture lit by LED k) with the ball at different places: `balls` holds a name for messages
/// (the capture folder) and the [`LightCalibration`] of each; the images are `width × height`
/// pixels of `pixel_size_mm`; the ball's diameter is `ball_diameter_mm`. See the module doc.
///
/// Errors: fewer than 2 captures; captures with different numbers of images; a silhouette more
/// than 10 % off the stated diameter (wrong pixel size or ball); rays of an LED that are
/// (nearly) parallel (balls too close together); an LED found below the sample plane.
pub fn calibrate_ring(
    balls: &[(String, LightCalibration)],
    width: usize,
    height: usize,
    pixel_size_mm: f64,
    ball_diameter_mm: f64,
) -> Result<RingCalibration> {
    if balls.len() < 2 {
        return Err(Error::parameter(
            "chrome-ball captures",
            format!(
                "{} given: triangulating the LEDs needs the ball at 2 or more places in the field",
                balls.len()
            ),
        ));
    }
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !positive(pixel_size_mm) || !positive(ball_diameter_mm) {
        return Err(Error::parameter(
            "ball diameter / pixel size",
            format!("{ball_diameter_mm} mm / {pixel_size_mm} mm: both must be positive"),
        ));
    }
    let leds = balls[0].1.directions.len();
    let radius_mm = 0.5 * ball_diameter_mm;
    let mut rays: Vec<Vec<(Vector3<f64>, Vector3<f64>)>> = vec![Vec::new(); leds];
    let mut ball_centres_mm = Vec::with_capacity(balls.len());
    for (name, ball) in balls {
        if ball.directions.len() != leds {
            return Err(Error::parameter(
                "chrome-ball captures",
                format!(
                    "{name} has {} images, but {} has {leds}: every capture needs one image per LED",
                    ball.directions.len(),
                    balls[0].0
                ),
            ));
        }
        let circle = ball.circle;
        let seen_mm = circle.radius_px * pixel_size_mm;
        if (seen_mm / radius_mm - 1.0).abs() > BALL_SIZE_TOLERANCE {
            return Err(Error::parameter(
                "ball diameter",
                format!(
                    "{name}: the ball's silhouette is {:.3} mm across ({:.1} px at {pixel_size_mm} mm/px), not the stated {ball_diameter_mm} mm: check the pixel size and the ball",
                    2.0 * seen_mm,
                    2.0 * circle.radius_px
                ),
            ));
        }
        let centre = Vector3::new(
            (circle.centre_px[0] - 0.5 * width as f64) * pixel_size_mm,
            (0.5 * height as f64 - circle.centre_px[1]) * pixel_size_mm,
            radius_mm,
        );
        ball_centres_mm.push([centre.x, centre.y, centre.z]);
        for (k, direction) in ball.directions.iter().enumerate() {
            let light = Vector3::from(*direction);
            // The sphere normal at the highlight bisects the view and light directions.
            let normal = (light + Vector3::z()).normalize();
            rays[k].push((centre + radius_mm * normal, light));
        }
    }
    let mut calibration = RingCalibration {
        positions_mm: Vec::with_capacity(leds),
        ray_rms_mm: Vec::with_capacity(leds),
        ray_spread_deg: Vec::with_capacity(leds),
        ball_centres_mm,
    };
    for (k, rays) in rays.iter().enumerate() {
        let mut normal_matrix = Matrix3::zeros();
        let mut rhs = Vector3::zeros();
        for (point, direction) in rays {
            let a = Matrix3::identity() - direction * direction.transpose();
            normal_matrix += a;
            rhs += a * point;
        }
        let smallest = normal_matrix
            .symmetric_eigenvalues()
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let spread = rays
            .iter()
            .flat_map(|(_, a)| rays.iter().map(move |(_, b)| a.angle(b)))
            .fold(0.0, f64::max)
            .to_degrees();
        let position = normal_matrix
            .try_inverse()
            .filter(|_| smallest > MIN_RAY_SPREAD * rays.len() as f64)
            .map(|inverse| inverse * rhs)
            .ok_or_else(|| {
                Error::parameter(
                    "chrome-ball captures",
                    format!(
                        "LED {k} (image {k}): its reflections in the balls are parallel within {spread:.2}°, so its distance is undetermined; place the ball farther apart (e.g. in opposite corners of the field)"
                    ),
                )
            })?;
        if position.z <= 0.0 {
            return Err(Error::parameter(
                "chrome-ball captures",
                format!(
                    "LED {k} (image {k}) triangulates below the sample plane ({:.2} mm): are the images in the same LED order in every capture?",
                    position.z
                ),
            ));
        }
        let rms = (rays
            .iter()
            .map(|(point, direction)| {
                let offset = position - point;
                (offset - offset.dot(direction) * direction).norm_squared()
            })
            .sum::<f64>()
            / rays.len() as f64)
            .sqrt();
        calibration
            .positions_mm
            .push([position.x, position.y, position.z]);
        calibration.ray_rms_mm.push(rms);
        calibration.ray_spread_deg.push(spread);
    }
    Ok(calibration)
}

/// [`calibrate_ring`] from chrome-ball capture folders (each read by
/// [`calibrate_lights_in_folder`], without masks); every folder must hold the same image names.
/// Returns the image names, the per-folder light calibrations and the ring calibration.
pub fn calibrate_ring_in_folders(
    dirs: &[&Path],
    pixel_size_mm: f64,
    ball_diameter_mm: f64,
) -> Result<(Vec<String>, Vec<LightCalibration>, RingCalibration)> {
    let mut balls = Vec::with_capacity(dirs.len());
    let mut names: Option<Vec<String>> = None;
    let mut size = None;
    for dir in dirs {
        let (images, calibration) = calibrate_lights_in_folder(dir, None)?;
        match &names {
            None => names = Some(images.clone()),
            Some(first) if *first != images => {
                return Err(Error::Image {
                    path: dir.to_path_buf(),
                    message: format!(
                    "holds the images {}, but {} holds {}: every capture needs the same LED images",
                    images.join(", "),
                    dirs[0].display(),
                    first.join(", ")
                ),
                })
            }
            Some(_) => {}
        }
        let (w, h) = calibration.image_size_px;
        match size {
            None => size = Some((w, h)),
            Some((sw, sh)) if (sw, sh) != (w, h) => {
                return Err(Error::Image {
                    path: dir.join(&images[0]),
                    message: format!(
                        "is {w}×{h} pixels, but the images of {} are {sw}×{sh}",
                        dirs[0].display()
                    ),
                })
            }
            Some(_) => {}
        }
        balls.push((dir.display().to_string(), calibration));
    }
    let (width, height) = size.ok_or_else(|| {
        Error::parameter("chrome-ball captures", "none given: at least 2 are needed")
    })?;
    let ring = calibrate_ring(&balls, width, height, pixel_size_mm, ball_diameter_mm)?;
    let lights = balls.into_iter().map(|(_, c)| c).collect();
    Ok((names.unwrap_or_default(), lights, ring))
}

impl RingCalibration {
    /// `calibration.json` of a ring calibration: `point_lights` ready for `capture.json`, and
    /// per LED and per ball what they rest on.
    pub fn to_json(&self, images: &[String], balls: &[LightCalibration]) -> serde_json::Value {
        let point_lights: Vec<serde_json::Value> = images
            .iter()
            .zip(&self.positions_mm)
            .map(|(image, position)| {
                serde_json::json!({"image": image, "position_mm": position, "intensity": 1.0})
            })
            .collect();
        let per_led: Vec<serde_json::Value> = images
            .iter()
            .zip(&self.ray_rms_mm)
            .zip(&self.ray_spread_deg)
            .map(|((image, rms), spread)| {
                serde_json::json!({"image": image, "ray_rms_mm": rms, "ray_spread_deg": spread})
            })
            .collect();
        let per_ball: Vec<serde_json::Value> = balls
            .iter()
            .zip(&self.ball_centres_mm)
            .map(|(ball, centre)| {
                serde_json::json!({
                    "centre_mm": centre,
                    "circle": {"centre_px": ball.circle.centre_px, "radius_px": ball.circle.radius_px},
                    "highlights_px": ball.highlights_px,
                })
            })
            .collect();
        serde_json::json!({
            "format": CALIBRATION_FORMAT,
            "method": "chrome balls on the sample plane, orthographic, least-squares intersection of reflected rays",
            "point_lights": point_lights,
            "leds": per_led,
            "balls": per_ball,
        })
    }
}

/// Reads an image as grey: Rec. 709 luminance of its samples scaled to [0, 1], taken as
/// LINEAR (no sRGB decoding — chrome-ball calibration images are usually linear, like the UW
/// data). Returns (width, height, samples row-major, top row first).
pub fn read_grey(path: &Path) -> Result<(usize, usize, Vec<f32>)> {
    let frame = Frame::read(path)?;
    let values: Vec<f32> = match &frame.samples {
        Samples::U8(v) => v.iter().map(|&s| f32::from(s) / 255.0).collect(),
        Samples::U16(v) => v.iter().map(|&s| f32::from(s) / 65535.0).collect(),
        Samples::F32(v) => v.clone(),
    };
    let grey = if frame.channels == 3 {
        values
            .chunks_exact(3)
            .map(|c| luminance([c[0], c[1], c[2]]))
            .collect()
    } else {
        values
    };
    if grey.len() != frame.width * frame.height {
        return Err(Error::Image {
            path: path.to_owned(),
            message: format!(
                "holds {} pixels, not {}×{}",
                grey.len(),
                frame.width,
                frame.height
            ),
        });
    }
    Ok((frame.width, frame.height, grey))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::capture::{Capture, Encoding, Manifest, ManifestLights};
    use std::path::PathBuf;

    const W: usize = 220;
    const H: usize = 170;
    const TRUE: Circle = Circle {
        centre_px: [108.3, 83.7],
        radius_px: 55.2,
    };

    fn unit(elevation_deg: f64, azimuth_deg: f64) -> Vector3<f64> {
        let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
        Vector3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin())
    }

    /// A grey disk (4×4 supersampled edge) over a textured background, with a Gaussian
    /// highlight where n = normalize(l + v) for each light of `lights`.
    fn render(circle: &Circle, lights: &[Vector3<f64>], disk_level: f32) -> Vec<f32> {
        let [cx, cy] = circle.centre_px;
        let r = circle.radius_px;
        let spots: Vec<[f64; 2]> = lights
            .iter()
            .map(|l| {
                let h = (l + Vector3::z()).normalize();
                [cx + r * h.x, cy - r * h.y]
            })
            .collect();
        let mut image = vec![0.0f32; W * H];
        for row in 0..H {
            for col in 0..W {
                let mut cover = 0.0;
                for sy in 0..4 {
                    for sx in 0..4 {
                        let x = col as f64 + (sx as f64 + 0.5) / 4.0;
                        let y = row as f64 + (sy as f64 + 0.5) / 4.0;
                        if (x - cx).hypot(y - cy) < r {
                            cover += 1.0 / 16.0;
                        }
                    }
                }
                let (x, y) = (col as f64 + 0.5, row as f64 + 0.5);
                let background = 0.1 + 0.05 * (0.7 * x).sin() * (0.5 * y).cos();
                let mut ball = f64::from(disk_level);
                for s in &spots {
                    let d2 = (x - s[0]).powi(2) + (y - s[1]).powi(2);
                    ball += 0.6 * (-d2 / (2.0 * 2.5 * 2.5)).exp();
                }
                image[row * W + col] = (cover * ball + (1.0 - cover) * background) as f32;
            }
        }
        image
    }

    fn angle_deg(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
        a.normalize()
            .dot(&b.normalize())
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }

    fn truth() -> Vec<Vector3<f64>> {
        [
            (85.0, 10.0),
            (70.0, 45.0),
            (60.0, 150.0),
            (50.0, 230.0),
            (40.0, 300.0),
            (35.0, 20.0),
        ]
        .iter()
        .map(|&(e, a)| unit(e, a))
        .collect()
    }

    #[test]
    fn calibrate_synthetic_mirror_ball() {
        let lights = truth();
        let images: Vec<(String, Vec<f32>)> = lights
            .iter()
            .enumerate()
            .map(|(k, l)| (format!("ball_{k}.png"), render(&TRUE, &[*l], 0.3)))
            .collect();
        let calibration = calibrate_lights(&images, W, H, None).unwrap();
        let c = calibration.circle;
        let centre_error =
            (c.centre_px[0] - TRUE.centre_px[0]).hypot(c.centre_px[1] - TRUE.centre_px[1]);
        let radius_error = (c.radius_px - TRUE.radius_px).abs();
        assert!(centre_error < 0.3 && radius_error < 0.3, "{c:?}");
        for (k, l) in lights.iter().enumerate() {
            let got = Vector3::from(calibration.directions[k]);
            assert!((got.norm() - 1.0).abs() < 1e-12);
            let error = angle_deg(&got, l);
            assert!(error < 0.5, "light {k}: {error:.3}° off");
            assert!(calibration.confidence[k] > 0.0 && calibration.confidence[k] <= 1.0);
        }
        // The mask path: a binary mask of the true disk.
        let mask: Vec<u8> = (0..W * H)
            .map(|i| {
                let (x, y) = ((i % W) as f64 + 0.5, (i / W) as f64 + 0.5);
                if (x - TRUE.centre_px[0]).hypot(y - TRUE.centre_px[1]) < TRUE.radius_px {
                    255
                } else {
                    0
                }
            })
            .collect();
        let m = fit_circle(Silhouette::Mask(&mask), W, H).unwrap();
        assert!((m.centre_px[0] - TRUE.centre_px[0]).abs() < 0.3, "{m:?}");
        assert!((m.centre_px[1] - TRUE.centre_px[1]).abs() < 0.3, "{m:?}");
        assert!((m.radius_px - TRUE.radius_px).abs() < 0.3, "{m:?}");
    }

    #[test]
    fn calibrate_light_from_highlight_geometry() {
        let c = Circle {
            centre_px: [10.0, 10.0],
            radius_px: 5.0,
        };
        // Centre of the ball: the light is behind the camera.
        assert!((light_from_highlight(&c, [10.0, 10.0]) - Vector3::z()).norm() < 1e-12);
        // Up (smaller row) on the ball at 45° normal tilt: the light is straight up (+y).
        let s = 5.0 * std::f64::consts::FRAC_1_SQRT_2;
        let l = light_from_highlight(&c, [10.0, 10.0 - s]);
        assert!((l - Vector3::y()).norm() < 1e-12, "{l}");
    }

    #[test]
    fn calibrate_rejects_bad_input() {
        // Flat noise: no ball.
        let mut state = 12345u64;
        let mut noise = || {
            (0..W * H)
                .map(|_| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    0.4 + 0.2 * ((state >> 40) as f32 / (1u64 << 24) as f32)
                })
                .collect::<Vec<f32>>()
        };
        let images: Vec<(String, Vec<f32>)> = (0..3)
            .map(|k| (format!("noise_{k}.png"), noise()))
            .collect();
        let e = calibrate_lights(&images, W, H, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no ball"), "{e}");

        // A ball cut by the border.
        let cut = Circle {
            centre_px: [30.0, 80.0],
            radius_px: 50.0,
        };
        let lights = truth();
        let images: Vec<(String, Vec<f32>)> = lights[..3]
            .iter()
            .enumerate()
            .map(|(k, l)| (format!("cut_{k}.png"), render(&cut, &[*l], 0.3)))
            .collect();
        let e = calibrate_lights(&images, W, H, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cut by the image border"), "{e}");

        // Two highlights in one image, then one saturated image.
        let mut images: Vec<(String, Vec<f32>)> = lights[..4]
            .iter()
            .enumerate()
            .map(|(k, l)| (format!("ball_{k}.png"), render(&TRUE, &[*l], 0.3)))
            .collect();
        images[2].1 = render(&TRUE, &[lights[1], lights[3]], 0.3);
        let e = calibrate_lights(&images, W, H, None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("ball_2.png") && e.contains("2 highlights"),
            "{e}"
        );
        images[2].1 = render(&TRUE, &[lights[2]], 1.0)
            .iter()
            .map(|v| v.min(1.0))
            .collect();
        let e = calibrate_lights(&images, W, H, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("ball_2.png") && e.contains("saturated"), "{e}");
        // Too few images, wrong length.
        assert!(calibrate_lights(&images[..2], W, H, None).is_err());
        images[1].1.pop();
        let e = calibrate_lights(&images, W, H, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("ball_1.png"), "{e}");
    }

    /// Grey linear images of a synthetic chrome ball on twill under `lights`, 640 × 480 at
    /// 0.015 mm/px, with noise and ±20 % LED gains.
    fn rendered_ball(
        lights: &crate::lights::LightModel,
        centre_mm: [f64; 2],
        diameter_mm: f64,
    ) -> Vec<(String, Vec<f32>)> {
        use crate::synth::{self, ChromeBall, LedResponse, RenderOptions, Surface};
        let sample = synth::sample_surface(Surface::Twill, 640, 480, 0.015, 3);
        let options = RenderOptions {
            noise_sigma: 0.003,
            seed: 5,
            led_response: LedResponse {
                gain_spread: 0.2,
                lobe_exponent: 1.0,
                vignetting: 0.2,
                seed: 1,
            },
            ..RenderOptions::default()
        };
        let ball = ChromeBall {
            centre_mm,
            diameter_mm,
        };
        synth::render_chrome_ball(&sample, &ball, lights, &options)
            .iter()
            .enumerate()
            .map(|(k, image)| {
                let grey = image
                    .as_slice()
                    .iter()
                    .map(|&p| luminance(p).min(1.0))
                    .collect();
                (format!("led_{k}.png"), grey)
            })
            .collect()
    }

    #[test]
    fn rendered_chrome_ball_gives_distant_directions_within_half_a_degree() {
        let truth = truth();
        let lights = crate::lights::LightModel::Distant {
            directions: truth.clone(),
        };
        let images = rendered_ball(&lights, [0.6, -0.4], 4.0);
        let calibration = calibrate_lights(&images, 640, 480, None).unwrap();
        for (k, l) in truth.iter().enumerate() {
            let error = angle_deg(&Vector3::from(calibration.directions[k]), l);
            assert!(error < 0.5, "light {k}: {error:.3}° off");
        }
    }

    #[test]
    fn ring_positions_triangulate_within_0_3_mm() {
        use crate::lights::Ring;
        use crate::synth::SynthLights;
        let ring = Ring {
            count: 8,
            radius_mm: 10.25,
            height_mm: 20.0,
            first_azimuth_deg: 0.0,
        };
        // A ring as built: every LED up to ~0.5 mm from where it was drawn.
        let built = SynthLights::jittered_ring(&ring, 0.3, 2);
        let SynthLights::Points { positions_mm, .. } = &built else {
            unreachable!()
        };
        let model = built.light_model();
        let places = [[-2.6, 1.5], [2.6, -1.5], [2.6, 1.5], [-2.6, -1.5]];
        let balls: Vec<(String, LightCalibration)> = places
            .iter()
            .map(|&centre| {
                let images = rendered_ball(&model, centre, 3.0);
                let name = format!("ball at {centre:?}");
                (name, calibrate_lights(&images, 640, 480, None).unwrap())
            })
            .collect();
        let calibration = calibrate_ring(&balls, 640, 480, 0.015, 3.0).unwrap();
        let mut worst: f64 = 0.0;
        for (k, (got, truth)) in calibration
            .positions_mm
            .iter()
            .zip(positions_mm)
            .enumerate()
        {
            let error = (Vector3::from(*got) - Vector3::from(*truth)).norm();
            eprintln!(
                "LED {k}: {got:.3?} vs {truth:.3?}: {error:.3} mm, ray rms {:.3} mm, spread {:.1}°",
                calibration.ray_rms_mm[k], calibration.ray_spread_deg[k]
            );
            worst = worst.max(error);
        }
        assert!(worst <= 0.3, "worst LED {worst:.3} mm off");
        for (centre, place) in calibration.ball_centres_mm.iter().zip(places) {
            assert!(
                (centre[0] - place[0]).hypot(centre[1] - place[1]) < 0.01,
                "{centre:?}"
            );
        }

        // Two captures at one place: the rays are parallel and the distance undetermined.
        let same = [balls[0].clone(), balls[0].clone()];
        let e = calibrate_ring(&same, 640, 480, 0.015, 3.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("parallel"), "{e}");
        // A wrong ball diameter or pixel size is caught by the silhouette.
        let e = calibrate_ring(&balls, 640, 480, 0.015, 4.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("ball at") && e.contains("not the stated 4 mm"),
            "{e}"
        );
        let e = calibrate_ring(&balls[..1], 640, 480, 0.015, 3.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("2 or more places"), "{e}");
    }

    fn uw() -> Option<PathBuf> {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/uw-psm");
        if dir.join("chrome/chrome.mask.png").is_file() && dir.join("gray/gray.mask.png").is_file()
        {
            Some(dir)
        } else {
            eprintln!(
                "skipped: UW photometric-stereo data not found at {}",
                dir.display()
            );
            None
        }
    }

    fn mask_of(path: &Path) -> (usize, usize, Vec<u8>) {
        let (w, h, grey) = read_grey(path).unwrap();
        (
            w,
            h,
            grey.iter().map(|v| (v * 255.0).round() as u8).collect(),
        )
    }

    /// Mean angular error (degrees) of a least-squares solve of the grey ball under `directions`,
    /// against the sphere normals of its mask's circle, inside 85 % of the radius.
    fn grey_ball_error(dir: &Path, directions: &[[f64; 3]]) -> f64 {
        let (w, h, mask) = mask_of(&dir.join("gray/gray.mask.png"));
        let circle = fit_circle(Silhouette::Mask(&mask), w, h).unwrap();
        let images: Vec<String> = (0..12).map(|k| format!("gray.{k}.png")).collect();
        let frames = images
            .iter()
            .map(|name| Frame::read(&dir.join("gray").join(name)).unwrap())
            .collect();
        let manifest = Manifest {
            pixel_size_mm: 1.0,
            encoding: Encoding::Linear,
            lights: ManifestLights::Distant {
                images,
                directions: directions.to_vec(),
            },
            dark: None,
            flat_field: None,
        };
        let capture = Capture::new(manifest, frames, None).unwrap();
        let solution = crate::solve::least_squares(&capture);
        let (mut sum, mut count) = (0.0, 0usize);
        for row in 0..h {
            for col in 0..w {
                let nx = (col as f64 + 0.5 - circle.centre_px[0]) / circle.radius_px;
                let ny = -(row as f64 + 0.5 - circle.centre_px[1]) / circle.radius_px;
                if nx.hypot(ny) >= 0.85 {
                    continue;
                }
                let truth = Vector3::new(nx, ny, (1.0 - nx * nx - ny * ny).sqrt());
                let n = solution.normals.get(col, row);
                let n = Vector3::new(f64::from(n[0]), f64::from(n[1]), f64::from(n[2]));
                sum += angle_deg(&n, &truth);
                count += 1;
            }
        }
        sum / count as f64
    }

    #[test]
    fn calibrate_uw_chrome_ball() {
        let Some(dir) = uw() else { return };
        let (w, h, mask) = mask_of(&dir.join("chrome/chrome.mask.png"));
        let images: Vec<(String, Vec<f32>)> = (0..12)
            .map(|k| {
                let name = format!("chrome.{k}.png");
                let (iw, ih, grey) = read_grey(&dir.join("chrome").join(&name)).unwrap();
                assert_eq!((iw, ih), (w, h));
                (name, grey)
            })
            .collect();
        let calibration = calibrate_lights(&images, w, h, Some(&mask)).unwrap();
        eprintln!("chrome ball: {:?}", calibration.circle);
        let published: Vec<[f64; 3]> = std::fs::read_to_string(dir.join("lights/lights.txt"))
            .unwrap()
            .lines()
            .skip(1)
            .filter(|l| !l.trim().is_empty())
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
                [v[0], v[1], v[2]]
            })
            .collect();
        assert_eq!(published.len(), 12);
        let mut total = 0.0;
        for (k, truth) in published.iter().enumerate() {
            let d = angle_deg(
                &Vector3::from(calibration.directions[k]),
                &Vector3::from(*truth),
            );
            eprintln!(
                "light {k}: highlight ({:.2}, {:.2}) px, confidence {:.2}, {d:.2}° from published",
                calibration.highlights_px[k][0],
                calibration.highlights_px[k][1],
                calibration.confidence[k]
            );
            total += d;
        }
        let mean = total / 12.0;
        eprintln!("mean difference from the published directions: {mean:.2}°");
        assert!(mean < 5.0, "{mean:.2}°");

        let ours = grey_ball_error(&dir, &calibration.directions);
        let theirs = grey_ball_error(&dir, &published);
        eprintln!("grey ball mean normal error: {ours:.2}° calibrated, {theirs:.2}° published");
        assert!(
            (theirs - 4.6).abs() < 0.2,
            "evaluation off: {theirs:.2}° with published lights"
        );
        assert!(ours <= 4.7, "{ours:.2}° with the calibrated lights");
    }
}
