//! The chrome ball's silhouette as a sub-pixel circle: boundary points where the profile
//! crosses halfway between the levels just inside and just outside the edge, an algebraic
//! (Kåsa 1976) least-squares fit, then a geometric Gauss–Newton refinement with iterative
//! 3·MAD outlier rejection.
//!
//! Pixel coordinates are continuous: pixel (column, row) covers [column, column + 1) ×
//! [row, row + 1), its centre is at (column + 0.5, row + 0.5), row downward.

use std::collections::VecDeque;

use nalgebra::{Matrix3, Vector3};

use crate::stats::inlier_band;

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
pub(crate) fn otsu_level(values: &[f32]) -> Option<f32> {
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
pub(crate) fn components(
    on: &[bool],
    width: usize,
    height: usize,
    eight: bool,
) -> (Vec<u32>, Vec<usize>) {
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
pub(crate) fn fill_holes(region: &[bool], width: usize, height: usize) -> Vec<bool> {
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
