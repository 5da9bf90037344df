//! The specular highlight on a chrome ball — the intensity-weighted centroid of the single
//! bright blob inside the disk, with its anti-aliased fringe — and the light direction it shows
//! by the law of reflection (orthographic camera, view v = (0, 0, 1)): l = 2(n·v)n − v.

use nalgebra::Vector3;

use crate::calibrate::circle::{components, Circle};

/// Blobs with fewer pixels than this, or less than this fraction of the brightest blob's
/// weight, are noise rather than a second highlight.
const MIN_BLOB_PX: usize = 3;
const MIN_BLOB_WEIGHT_FRACTION: f64 = 0.05;
/// Highlight threshold, relative to the brightest pixel in the disk.
const HIGHLIGHT_LEVEL: f32 = 0.9;

/// A highlight: its centroid and its spread.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Highlight {
    pub(crate) centre_px: [f64; 2],
    /// RMS weighted distance of the blob's pixels from the centroid, pixels.
    pub(crate) spread_px: f64,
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

pub(crate) fn highlight(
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
    let base = crate::stats::median(&mut border);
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
