//! Adaptive triangulation of a height field to a maximum vertical error or a triangle budget:
//! greedy insertion (Garland & Heckbert 1995, "Fast polygonal approximation of terrains and
//! height fields", CMU-CS-95-181, algorithm III) into a Delaunay triangulation, as in mapbox's
//! Delatin and fogleman's `hmm`.
//!
//! Vertices are pixel centres. It starts from the four corner pixels (two triangles) and, while
//! the worst triangle's error exceeds the tolerance and the budget allows, inserts that
//! triangle's worst pixel: the triangle is split in three (in four with its neighbour when the
//! pixel lies on an edge, in two on the field's border), and edges that fail the Delaunay
//! empty-circle test are flipped. Every new triangle is rasterised once to find its worst pixel,
//! and a max-heap orders the triangles by it.
//!
//! **The error** of the result is `max |h(c, r) − m(c, r)|` over **every pixel centre**
//! `(c, r)`, where `h` is the height field and `m` the piecewise-linear mesh (the plane through a
//! triangle's three vertex heights, evaluated at the centre in pixel coordinates). Each pixel
//! centre lies in at least one triangle, closed edges included; each triangle's heap key is the
//! largest deviation over the pixel centres it contains, so when the largest key is at most the
//! tolerance, every pixel is — the bound is exact on the pixel grid, not an estimate. (Between
//! pixel centres the field is not defined, so nothing is claimed there.) Inside tests use
//! integer orientation, so no pixel is missed by rounding.
//!
//! **Defaults** ([`AdaptiveOptions::default`]): the error is at least [`NOISE_MULTIPLE`] times
//! the height's pixel-scale noise σ ([`height_noise`]) where that is above the requested error,
//! so the mesh follows the surface rather than its noise; and without a budget of its own a
//! mesh stays within [`DEFAULT_TRIANGLES_PER_PIXEL`] triangles per pixel (a sixteenth of the
//! full grid's): where the error would need more, it is doubled until the tiles fit, so the
//! meshing's time and memory stay bounded ([`super::mesh_memory`]) and a noisy scan gets the
//! mesh of its relief, not of its noise. (Past that share the full grid is the better mesh.)
//!
//! **Noise** ([`height_noise`]): the response of the height to J. Immerkær's mask
//! `[1 −2 1; −2 4 −2; 1 −2 1]` ("Fast noise variance estimation", Computer Vision and Image
//! Understanding 64(2), 1996) is a second difference in both directions, blind to planes and
//! to the slopes a surface has, of variance 36σ² for white noise of σ; σ is taken from the
//! median of its magnitude (σ = median |r| / (0.6745 · 6)), which a minority of steep texture
//! does not move — the pixel-to-pixel jitter that photometric-stereo heights carry.
//!
//! **Tiles.** The field is cut into tiles of about [`TILE_PX`]
//! pixels. Every tile border (the field's own border included) is first simplified as a
//! profile — the 1D case of the same greedy insertion, its bound exact on the border's pixels
//! — and each tile is then refined from its border vertices with candidates strictly inside
//! it. Neighbours therefore share exactly the same border vertices (no crack, no T-junction),
//! every pixel centre is bounded by its tile or its border profile, and the tiles run in
//! parallel. When the tiles together would pass the triangle budget (counted as they refine,
//! so the meshing stops there), a budget given by the caller is spent by one greedy order over
//! the whole field, which decides which triangles it buys; the default budget doubles the error
//! instead and meshes the tiles again. Either way the result is the tiles' exactly when they
//! fit, and the same on every run.
//!
//! The result is a triangulation of the whole rectangle of pixel centres whose border vertices
//! are exactly the field-border pixels kept, so a solid's walls ([`super::Mesh`]) close on
//! them.
//!
//! Cost: each insertion rasterises the few triangles it creates (row spans from the integer
//! edge functions, then a vectorised maximum); a greedy order over a region of n pixels visits
//! each pixel about log n times, which the small tiles keep short.

use std::collections::HashMap;

use rayon::prelude::*;

use crate::error::{Error, Result};

use crate::grid::Grid;

/// The error an adaptive mesh is held to is at least this many times the height's pixel-scale
/// noise, when [`AdaptiveOptions::above_noise`]. Integration makes the noise of a height field
/// correlated over many pixels, so its departures from a plane over a tile are several times
/// its pixel-to-pixel σ: on rendered twill and sandpaper scans with sensor noise 0.01–0.1 the
/// default budget was met at 12–15σ (from 3σ by doubling); 8σ starts near that.
pub const NOISE_MULTIPLE: f64 = 8.0;

/// Triangles per pixel an adaptive mesh stays within without a budget of its own: a sixteenth
/// of the full grid's two (module doc; the reconstructed twill sample needs a seventieth at
/// 1 µm).
pub const DEFAULT_TRIANGLES_PER_PIXEL: f64 = 0.125;

/// How finely [`super::Mesh::adaptive`] approximates the height field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveOptions {
    /// Largest vertical deviation of the mesh from the field at any pixel centre, µm, in the
    /// mesh's z (after relief exaggeration); ≥ 0 (0 inserts until the mesh is exact or the
    /// budget is spent).
    pub max_error_um: f64,
    /// Stop once the sheet has this many triangles (≥ 2), even above the error; `None`:
    /// [`DEFAULT_TRIANGLES_PER_PIXEL`] of the field's pixels.
    pub max_triangles: Option<usize>,
    /// Raise the error to [`NOISE_MULTIPLE`] times the height's measured pixel-scale noise
    /// where that is larger ([`height_noise`]), so the mesh does not triangulate the noise.
    pub above_noise: bool,
}

impl Default for AdaptiveOptions {
    /// 1 µm or 8σ of the height's noise, whichever is larger ([`NOISE_MULTIPLE`]); at most a
    /// sixteenth of the grid's triangles. 1 µm is a tenth to a hundredth of the relief of a fabric or leather scan and
    /// below what photometric stereo resolves in height (a few µm at 15 µm/px), so the mesh
    /// keeps everything the reconstruction measured above its noise; and below any printer's Z
    /// resolution.
    fn default() -> Self {
        AdaptiveOptions {
            max_error_um: 1.0,
            max_triangles: None,
            above_noise: true,
        }
    }
}

/// The stop conditions an adaptive mesh was made with, for its report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adapted {
    /// The largest deviation left at any pixel centre, µm in the mesh's z.
    pub deviation_um: f64,
    /// The error it was held to, µm in the mesh's z (the requested one, or the noise's).
    pub tolerance_um: f64,
    /// The triangle budget it stopped at (the requested one, or the default).
    pub max_triangles: usize,
    /// The height's pixel-scale noise σ, µm in the mesh's z, when it was measured.
    pub height_noise_um: Option<f64>,
}

/// The pixel-scale noise σ of `heights`, in their unit (module doc): from the median of the
/// Immerkær mask's response over every fourth row's interior pixels; 0 for a field under 3 × 3.
pub fn height_noise(heights: &Grid<f32>) -> f64 {
    let (w, h) = (heights.width(), heights.height());
    if w < 3 || h < 3 {
        return 0.0;
    }
    let mut responses: Vec<f32> = (1..h - 1)
        .step_by(4)
        .flat_map(|r| {
            let (up, row, down) = (heights.row(r - 1), heights.row(r), heights.row(r + 1));
            (1..w - 1).map(move |c| {
                let at = |line: &[f32], k: usize| line[k] as f64;
                let response = at(up, c - 1) - 2.0 * at(up, c) + at(up, c + 1)
                    - 2.0 * (at(row, c - 1) - 2.0 * at(row, c) + at(row, c + 1))
                    + at(down, c - 1)
                    - 2.0 * at(down, c)
                    + at(down, c + 1);
                response.abs() as f32
            })
        })
        .collect();
    let middle = responses.len() / 2;
    let (_, &mut median, _) = responses.select_nth_unstable_by(middle, f32::total_cmp);
    median as f64 / (0.674_489_75 * 6.0)
}

impl AdaptiveOptions {
    /// Fails on a negative or non-finite error or a budget below 2 triangles.
    pub fn check(&self) -> Result<()> {
        if !(self.max_error_um.is_finite() && self.max_error_um >= 0.0) {
            return Err(Error::parameter(
                "mesh error",
                format!("{} µm; must be finite and ≥ 0", self.max_error_um),
            ));
        }
        if let Some(budget) = self.max_triangles.filter(|&b| b < 2) {
            return Err(Error::parameter(
                "mesh triangle budget",
                format!("{budget}; must be at least 2 (the two triangles of the rectangle)"),
            ));
        }
        Ok(())
    }

    /// The triangle budget for a `size` field: the given one, else the default.
    pub fn budget(&self, (w, h): (usize, usize)) -> usize {
        self.max_triangles.unwrap_or_else(|| {
            ((w.saturating_mul(h) as f64 * DEFAULT_TRIANGLES_PER_PIXEL) as usize).max(2)
        })
    }
}

/// A triangulation of pixel centres.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Triangulation {
    /// `(column, row)` of each vertex.
    pub(crate) pixels: Vec<[u32; 2]>,
    /// Vertex indices, counter-clockwise seen from +z (y up, against the row index).
    pub(crate) triangles: Vec<[u32; 3]>,
    /// The largest deviation left at any pixel centre, in the heights' unit.
    pub(crate) max_error: f64,
}

/// What a triangulation does when its tiles would pass the budget (module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum OverBudget {
    /// One greedy order over the whole field spends the budget (a caller's budget).
    Greedy,
    /// The error is doubled until the tiles fit (the default budget).
    RaiseError,
}

/// Triangulates `heights` (finite, at least 2 × 2) until no pixel centre deviates by more than
/// `tolerance` (the heights' unit) or the triangles reach `max_triangles`: in tiles meshed in
/// parallel while they fit the budget, else as `over` says (module doc). Returns the
/// triangulation and the tolerance it was made to.
pub(crate) fn triangulate(
    heights: &Grid<f32>,
    tolerance: f64,
    max_triangles: usize,
    over: OverBudget,
) -> (Triangulation, f64) {
    let whole = Rect {
        x0: 0,
        y0: 0,
        x1: heights.width() as i64 - 1,
        y1: heights.height() as i64 - 1,
    };
    let tiles = (whole.x1 as usize).div_ceil(TILE_PX as usize)
        * (whole.y1 as usize).div_ceil(TILE_PX as usize);
    // The finite heights' range (non-finite ones are not meshed; none: 0).
    let finite = || heights.as_slice().iter().copied().filter(|v| v.is_finite());
    let range = finite().fold(f32::MIN, f32::max) - finite().fold(f32::MAX, f32::min);
    let range = range.max(0.0) as f64;
    let mut tolerance = tolerance;
    let raise = |tolerance: f64| {
        if tolerance > 0.0 {
            2.0 * tolerance
        } else {
            (range * 1e-6).max(f64::MIN_POSITIVE)
        }
    };
    // Raising the error ends at the field's range, where a tile needs only its corners; a
    // budget under four triangles a tile cannot be met by tiles at all.
    let can_raise = over == OverBudget::RaiseError && max_triangles >= 4 * tiles;
    if can_raise && tiles >= 4 * SAMPLE_STRIDE {
        // Every SAMPLE_STRIDE-th tile first: the error is raised until they would fit three
        // quarters of the budget, so the whole field is meshed about once.
        let share = max_triangles / SAMPLE_STRIDE * 3 / 4;
        while tolerance <= range && tiled(heights, whole, tolerance, share, SAMPLE_STRIDE).is_none()
        {
            tolerance = raise(tolerance);
        }
    }
    if over == OverBudget::Greedy || can_raise {
        loop {
            if let Some(tiled) = tiled(heights, whole, tolerance, max_triangles, 1) {
                return (tiled, tolerance);
            }
            if over == OverBudget::Greedy || tolerance > range {
                break;
            }
            tolerance = raise(tolerance);
        }
    }
    // One greedy order over the whole field decides what the budget buys.
    let mut delatin = Delatin::new(heights, whole, None);
    while delatin.worst_error() > tolerance && delatin.triangles.len() / 3 < max_triangles {
        delatin.step();
        delatin.flush();
    }
    (delatin.finish(), tolerance)
}

/// A rectangle of pixel centres, corners included.
#[derive(Debug, Clone, Copy)]
struct Rect {
    x0: i64,
    y0: i64,
    x1: i64,
    y1: i64,
}

/// Tile side, pixels. Measured on the reconstructed twill at 1 µm (640×480; instructions
/// under callgrind and triangles): tiles of 256, 64, 32, 16 and 8 px need 28 311, 27 431,
/// 26 782, 24 632 and 25 471 triangles and about 300, 220, 175, 110 and 70 M instructions in
/// the triangulation. The border profiles are cheap and nearly as sparse as the 2D insertion
/// would make them, and short greedy orders rasterise each pixel fewer times; 16 gives the
/// fewest triangles at a third of the 256-px cost.
const TILE_PX: i64 = 16;

/// One tile in this many is meshed to find the error a budget allows ([`triangulate`]).
const SAMPLE_STRIDE: usize = 8;

/// The tiled triangulation: every tile border — the field's own border included — is first
/// simplified as a profile ([`simplify_profile`]: the 1D greedy insertion, bound exact on its
/// pixels), then each tile is refined from its border vertices with candidates only strictly
/// inside it, so neighbours share exactly the same border vertices and no crack can open.
/// `None` as soon as the tiles' triangles pass `max_triangles` (counted as they refine: the sum
/// only grows, so whether it passes does not depend on the tiles' order). With `stride` > 1 only
/// every `stride`-th tile is meshed (a sample of the field's need).
fn tiled(
    heights: &Grid<f32>,
    whole: Rect,
    tolerance: f64,
    max_triangles: usize,
    stride: usize,
) -> Option<Triangulation> {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let (spent, over) = (AtomicUsize::new(0), AtomicBool::new(false));
    let cuts = |n: i64| {
        let tiles = (n + TILE_PX - 1) / TILE_PX;
        (0..=tiles)
            .map(move |k| k * n / tiles)
            .collect::<Vec<i64>>()
    };
    let (xs, ys) = (cuts(whole.x1), cuts(whole.y1));
    let height = |x: i64, y: i64| heights.row(y as usize)[x as usize] as f64;
    // Vertices kept along each horizontal segment (row ys[j], columns xs[i]..xs[i+1]) and each
    // vertical one (column xs[i], rows ys[j]..ys[j+1]), as offsets from the segment's start.
    let mut border_error = 0f64;
    let mut simplify = |n: i64, at: &dyn Fn(i64) -> f64| {
        let (kept, error) = simplify_profile(n, at, tolerance);
        border_error = border_error.max(error);
        kept
    };
    let tiles: Vec<(usize, usize)> = (0..ys.len() - 1)
        .flat_map(|j| (0..xs.len() - 1).map(move |i| (i, j)))
        .step_by(stride.max(1))
        .collect();
    // Only the segments of the tiles meshed (all of them without a stride).
    let columns = xs.len() - 1;
    let mut wanted_h = vec![false; ys.len() * columns];
    let mut wanted_v = vec![false; xs.len() * (ys.len() - 1)];
    for &(i, j) in &tiles {
        wanted_h[j * columns + i] = true;
        wanted_h[(j + 1) * columns + i] = true;
        wanted_v[i * (ys.len() - 1) + j] = true;
        wanted_v[(i + 1) * (ys.len() - 1) + j] = true;
    }
    let horizontal: Vec<Vec<Vec<i64>>> = ys
        .iter()
        .enumerate()
        .map(|(j, &y)| {
            xs.windows(2)
                .enumerate()
                .map(|(i, x)| {
                    if wanted_h[j * columns + i] {
                        simplify(x[1] - x[0], &|k| height(x[0] + k, y))
                    } else {
                        Vec::new()
                    }
                })
                .collect()
        })
        .collect();
    let vertical: Vec<Vec<Vec<i64>>> = xs
        .iter()
        .enumerate()
        .map(|(i, &x)| {
            ys.windows(2)
                .enumerate()
                .map(|(j, y)| {
                    if wanted_v[i * (ys.len() - 1) + j] {
                        simplify(y[1] - y[0], &|k| height(x, y[0] + k))
                    } else {
                        Vec::new()
                    }
                })
                .collect()
        })
        .collect();
    let meshed: Vec<Triangulation> = tiles
        .par_iter()
        .map(|&(i, j)| -> Option<Triangulation> {
            let rect = Rect {
                x0: xs[i],
                y0: ys[j],
                x1: xs[i + 1],
                y1: ys[j + 1],
            };
            let mut border: Vec<[i64; 2]> = Vec::new();
            for (y, kept) in [
                (rect.y0, &horizontal[j][i]),
                (rect.y1, &horizontal[j + 1][i]),
            ] {
                border.extend(kept.iter().map(|&k| [rect.x0 + k, y]));
            }
            for (x, kept) in [(rect.x0, &vertical[i][j]), (rect.x1, &vertical[i + 1][j])] {
                border.extend(kept.iter().map(|&k| [x, rect.y0 + k]));
            }
            let mut delatin = Delatin::new(heights, rect, Some(&border));
            let mut counted = delatin.triangles.len() / 3;
            let add = |triangles: usize| {
                let total = spent.fetch_add(triangles, Ordering::Relaxed) + triangles;
                if total > max_triangles {
                    over.store(true, Ordering::Relaxed);
                }
            };
            add(counted);
            while delatin.worst_error() > tolerance {
                if over.load(Ordering::Relaxed) {
                    return None;
                }
                delatin.step();
                delatin.flush();
                let now = delatin.triangles.len() / 3;
                add(now - counted);
                counted = now;
            }
            Some(delatin.finish())
        })
        .collect::<Option<Vec<_>>>()?;
    if over.load(Ordering::Relaxed) {
        return None;
    }

    // One vertex per pixel: tiles share their border vertices.
    let mut merged = Triangulation {
        pixels: Vec::new(),
        triangles: Vec::new(),
        max_error: border_error,
    };
    let mut shared: HashMap<[u32; 2], u32> = HashMap::new();
    for (tile, &(i, j)) in meshed.into_iter().zip(&tiles) {
        let on_border = |[x, y]: [u32; 2]| {
            let (x, y) = (x as i64, y as i64);
            x == xs[i] || x == xs[i + 1] || y == ys[j] || y == ys[j + 1]
        };
        let global: Vec<u32> = tile
            .pixels
            .iter()
            .map(|&p| {
                let next = merged.pixels.len() as u32;
                let id = if on_border(p) {
                    *shared.entry(p).or_insert(next)
                } else {
                    next
                };
                if id == next {
                    merged.pixels.push(p);
                }
                id
            })
            .collect();
        merged
            .triangles
            .extend(tile.triangles.iter().map(|t| t.map(|v| global[v as usize])));
        merged.max_error = merged.max_error.max(tile.max_error);
    }
    Some(merged)
}

/// The offsets `0 ..= n` kept along a profile `at(0 ..= n)` so that its linear interpolation
/// is within `tolerance` at every offset (both ends always kept; greedy insertion of the worst
/// offset, the 1D case of the 2D scheme), and the largest deviation left.
fn simplify_profile(n: i64, at: &dyn Fn(i64) -> f64, tolerance: f64) -> (Vec<i64>, f64) {
    let mut kept = vec![0, n];
    let mut error = 0f64;
    let mut spans = vec![(0, n)];
    while let Some((a, b)) = spans.pop() {
        let (za, zb) = (at(a), at(b));
        let mut worst = (a, 0f64);
        for i in a + 1..b {
            let line = za + (zb - za) * (i - a) as f64 / (b - a) as f64;
            let dz = (at(i) - line).abs();
            if dz > worst.1 {
                worst = (i, dz);
            }
        }
        if worst.1 > tolerance {
            kept.push(worst.0);
            spans.push((a, worst.0));
            spans.push((worst.0, b));
        } else {
            error = error.max(worst.1);
        }
    }
    kept.sort_unstable();
    (kept, error)
}

/// Twice the signed area of (a, b, c), positive when counter-clockwise seen from +z: pixel rows
/// grow downward, so this is the clockwise turn in (column, row).
fn orient(a: [i64; 2], b: [i64; 2], c: [i64; 2]) -> i64 {
    (b[0] - c[0]) * (a[1] - c[1]) - (b[1] - c[1]) * (a[0] - c[0])
}

/// Whether `p` lies strictly inside the circle through a, b, c (in that orientation).
fn in_circle(a: [i64; 2], b: [i64; 2], c: [i64; 2], p: [i64; 2]) -> bool {
    let (dx, dy) = ((a[0] - p[0]) as i128, (a[1] - p[1]) as i128);
    let (ex, ey) = ((b[0] - p[0]) as i128, (b[1] - p[1]) as i128);
    let (fx, fy) = ((c[0] - p[0]) as i128, (c[1] - p[1]) as i128);
    let ap = dx * dx + dy * dy;
    let bp = ex * ex + ey * ey;
    let cp = fx * fx + fy * fy;
    dx * (ey * cp - bp * fy) - dy * (ex * cp - bp * fx) + ap * (ex * fy - ey * fx) < 0
}

/// Calls `span(first pixel, count, base, slope)` for each row's run of pixel centres inside the
/// counter-clockwise triangle `p` (closed edges) and inside `search`, where the plane through
/// the vertex values `z` is `base + slope·i` at the run's i-th pixel. The runs follow exactly
/// from the three integer edge functions, so no pixel is missed or counted outside.
fn for_each_span(
    p: [[i64; 2]; 3],
    z: [f64; 3],
    search: Rect,
    mut span: impl FnMut([i64; 2], usize, f64, f64),
) {
    let [p0, p1, p2] = p;
    let min = [0, 1].map(|k| p0[k].min(p1[k]).min(p2[k]));
    let max = [0, 1].map(|k| p0[k].max(p1[k]).max(p2[k]));
    let rows = min[1].max(search.y0)..=max[1].min(search.y1);
    let columns = (
        min[0].max(search.x0) - min[0],
        max[0].min(search.x1) - min[0],
    );
    // Edge functions (twice the barycentric weights times the area) at the box's first column
    // of the row, with their steps along x (a) and y (b).
    let mut w = [
        orient(p1, p2, min),
        orient(p2, p0, min),
        orient(p0, p1, min),
    ];
    let a = [p2[1] - p1[1], p0[1] - p2[1], p1[1] - p0[1]];
    let b = [p1[0] - p2[0], p2[0] - p0[0], p0[0] - p1[0]];
    let area = orient(p0, p1, p2) as f64;
    let z = z.map(|z| z / area);
    let slope = z[0] * a[0] as f64 + z[1] * a[1] as f64 + z[2] * a[2] as f64;
    let mut edge = [0i64; 3];
    for k in 0..3 {
        w[k] += b[k] * (rows.start() - min[1]);
    }
    for y in rows {
        // Columns `min + lo ..= min + hi` have every w_k + a_k·dx ≥ 0 (and are searched): each
        // edge's first (a_k > 0) or last (a_k < 0) such dx, walked from the row above (an edge
        // moves by about b_k/a_k a row, so the walks add up to the perimeter).
        let (mut lo, mut hi) = columns;
        for k in 0..3 {
            let (w, a, edge) = (w[k], a[k], &mut edge[k]);
            match a.signum() {
                1 => {
                    while w + a * *edge < 0 {
                        *edge += 1;
                    }
                    while w + a * (*edge - 1) >= 0 {
                        *edge -= 1;
                    }
                    lo = lo.max(*edge);
                }
                -1 => {
                    while w + a * *edge < 0 {
                        *edge -= 1;
                    }
                    while w + a * (*edge + 1) >= 0 {
                        *edge += 1;
                    }
                    hi = hi.min(*edge);
                }
                _ if w < 0 => hi = -1,
                _ => {}
            }
        }
        if lo <= hi {
            let base = z[0] * (w[0] + a[0] * lo) as f64
                + z[1] * (w[1] + a[1] * lo) as f64
                + z[2] * (w[2] + a[2] * lo) as f64;
            span([min[0] + lo, y], (hi - lo + 1) as usize, base, slope);
        }
        for k in 0..3 {
            w[k] += b[k];
        }
    }
}

/// The piecewise-linear surface of `triangulation` with vertex values `z`, at every pixel
/// centre of a `width × height` field: what the mesh holds where the field had pixels.
pub(crate) fn interpolate(
    triangulation: &Triangulation,
    z: &[f64],
    (width, height): (usize, usize),
) -> Grid<f32> {
    let whole = Rect {
        x0: 0,
        y0: 0,
        x1: width as i64 - 1,
        y1: height as i64 - 1,
    };
    let mut out = Grid::filled(width, height, 0f32);
    let cells = out.as_mut_slice();
    for t in &triangulation.triangles {
        let p = t.map(|v| triangulation.pixels[v as usize].map(i64::from));
        for_each_span(
            p,
            t.map(|v| z[v as usize]),
            whole,
            |[x, y], count, base, slope| {
                let start = y as usize * width + x as usize;
                for (i, cell) in cells[start..start + count].iter_mut().enumerate() {
                    *cell = (base + slope * i as f64) as f32;
                }
            },
        );
    }
    out
}

/// |plane − height| at offset `x` along a span: the one formula both scans use, so the second
/// finds the maximum the first saw.
#[inline(always)]
fn deviation(base: f64, slope: f64, x: f64, h: f32) -> f64 {
    (base + slope * x - h as f64).abs()
}

/// The largest [`deviation`] along `span`, in four independent lanes the compiler vectorises
/// (offsets counted in exact f64 integers; the rare row that beats the triangle's worst so far
/// is scanned again for the pixel).
fn largest_deviation(span: &[f32], base: f64, slope: f64) -> f64 {
    let mut largest = [0.0f64; 4];
    let mut x = [0.0, 1.0, 2.0, 3.0];
    let chunks = span.chunks_exact(4);
    let rest = chunks.remainder();
    for chunk in chunks {
        for l in 0..4 {
            let dz = deviation(base, slope, x[l], chunk[l]);
            largest[l] = if dz > largest[l] { dz } else { largest[l] };
            x[l] += 4.0;
        }
    }
    for (l, &h) in rest.iter().enumerate() {
        let dz = deviation(base, slope, x[l], h);
        largest[l] = if dz > largest[l] { dz } else { largest[l] };
    }
    largest[0].max(largest[1]).max(largest[2].max(largest[3]))
}

const NONE: i32 = -1;

/// The triangulation under construction: triangles as vertex triples with, per half-edge, the
/// opposite half-edge (`NONE` on the border); half-edge `3t + k` runs from vertex k to k + 1 of
/// triangle t.
struct Delatin<'a> {
    heights: &'a [f32],
    width: usize,
    /// The pixels that may become vertices.
    search: Rect,
    coords: Vec<[i64; 2]>,
    triangles: Vec<u32>,
    halfedges: Vec<i32>,
    /// Per triangle: its worst pixel and that pixel's deviation (its heap key).
    candidates: Vec<[i64; 2]>,
    errors: Vec<f64>,
    /// Per triangle: its position in `heap`, `NONE` if not queued.
    heap_index: Vec<i32>,
    /// A max-heap of triangles by `errors`.
    heap: Vec<u32>,
    /// Triangles created since the last flush, not rasterised yet.
    pending: Vec<u32>,
}

impl<'a> Delatin<'a> {
    /// The two triangles of `rect`; with `border`, those border pixels inserted first and
    /// candidates sought only strictly inside `rect` (a tile whose border is fixed).
    fn new(heights: &'a Grid<f32>, rect: Rect, border: Option<&[[i64; 2]]>) -> Delatin<'a> {
        let mut d = Delatin {
            heights: heights.as_slice(),
            width: heights.width(),
            search: match border {
                Some(_) => Rect {
                    x0: rect.x0 + 1,
                    y0: rect.y0 + 1,
                    x1: rect.x1 - 1,
                    y1: rect.y1 - 1,
                },
                None => rect,
            },
            coords: Vec::new(),
            triangles: Vec::new(),
            halfedges: Vec::new(),
            candidates: Vec::new(),
            errors: Vec::new(),
            heap_index: Vec::new(),
            heap: Vec::new(),
            pending: Vec::new(),
        };
        let p0 = d.add_point([rect.x0, rect.y0]);
        let p1 = d.add_point([rect.x1, rect.y0]);
        let p2 = d.add_point([rect.x0, rect.y1]);
        let p3 = d.add_point([rect.x1, rect.y1]);
        let t0 = d.add_triangle([p3, p0, p2], [NONE; 3], None);
        d.add_triangle([p0, p3, p1], [t0 as i32, NONE, NONE], None);
        for &p in border.unwrap_or_default() {
            if d.coords[..4].contains(&p) {
                continue;
            }
            // The border half-edge through p.
            let e = (0..d.halfedges.len())
                .find(|&e| {
                    let (a, b) = (
                        d.coords[d.triangles[e] as usize],
                        d.coords[d.triangles[e - e % 3 + (e + 1) % 3] as usize],
                    );
                    d.halfedges[e] == NONE
                        && orient(a, b, p) == 0
                        && (0..2).all(|k| a[k].min(b[k]) <= p[k] && p[k] <= a[k].max(b[k]))
                })
                .expect("a border pixel lies on a border edge");
            let pn = d.add_point(p);
            d.unqueue(e / 3);
            d.split_edge(pn, e);
        }
        d.flush();
        d
    }

    fn worst_error(&self) -> f64 {
        self.heap.first().map_or(0.0, |&t| self.errors[t as usize])
    }

    fn height(&self, p: [i64; 2]) -> f64 {
        self.heights[p[1] as usize * self.width + p[0] as usize] as f64
    }

    fn add_point(&mut self, p: [i64; 2]) -> u32 {
        self.coords.push(p);
        (self.coords.len() - 1) as u32
    }

    /// Writes triangle `vertices` with opposite half-edges `opposite` at half-edge `at` (a new
    /// slot when `None`), links the neighbours back, and queues it for rasterisation. Returns its
    /// first half-edge.
    fn add_triangle(&mut self, vertices: [u32; 3], opposite: [i32; 3], at: Option<usize>) -> usize {
        let e = at.unwrap_or(self.triangles.len());
        let t = e / 3;
        if e == self.triangles.len() {
            self.triangles.extend_from_slice(&vertices);
            self.halfedges.extend_from_slice(&opposite);
            self.candidates.push([0, 0]);
            self.errors.push(0.0);
            self.heap_index.push(NONE);
        } else {
            self.triangles[e..e + 3].copy_from_slice(&vertices);
            self.halfedges[e..e + 3].copy_from_slice(&opposite);
            self.heap_index[t] = NONE;
        }
        for (k, &o) in opposite.iter().enumerate() {
            if o >= 0 {
                self.halfedges[o as usize] = (e + k) as i32;
            }
        }
        self.pending.push(t as u32);
        e
    }

    /// Rasterises the pending triangles and queues them.
    fn flush(&mut self) {
        while let Some(t) = self.pending.pop() {
            let t = t as usize;
            let [a, b, c] = [0, 1, 2].map(|k| self.coords[self.triangles[3 * t + k] as usize]);
            let (candidate, error) = self.find_candidate(a, b, c);
            self.candidates[t] = candidate;
            self.errors[t] = error;
            self.heap_push(t);
        }
    }

    /// The pixel centre of triangle (p0, p1, p2) farthest from its plane, and that distance
    /// (0 when it is a vertex), among the pixels `search` allows.
    fn find_candidate(&self, p0: [i64; 2], p1: [i64; 2], p2: [i64; 2]) -> ([i64; 2], f64) {
        let mut worst = (p0, 0.0f64);
        let z = [p0, p1, p2].map(|p| self.height(p));
        for_each_span(
            [p0, p1, p2],
            z,
            self.search,
            |[x, y], count, base, slope| {
                let start = y as usize * self.width + x as usize;
                let span = &self.heights[start..start + count];
                if largest_deviation(span, base, slope) > worst.1 {
                    for (i, &h) in span.iter().enumerate() {
                        let dz = deviation(base, slope, i as f64, h);
                        if dz > worst.1 {
                            worst = ([x + i as i64, y], dz);
                        }
                    }
                }
            },
        );
        // A vertex's own height may come back an ulp off through the division by the area.
        if [p0, p1, p2].contains(&worst.0) {
            worst.1 = 0.0;
        }
        worst
    }

    /// Inserts the worst triangle's worst pixel.
    fn step(&mut self) {
        let t = self.heap_pop();
        let e0 = 3 * t;
        let [p0, p1, p2] = [0, 1, 2].map(|k| self.triangles[e0 + k]);
        let [a, b, c] = [p0, p1, p2].map(|p| self.coords[p as usize]);
        let p = self.candidates[t];
        let pn = self.add_point(p);
        if orient(a, b, p) == 0 {
            self.split_edge(pn, e0);
        } else if orient(b, c, p) == 0 {
            self.split_edge(pn, e0 + 1);
        } else if orient(c, a, p) == 0 {
            self.split_edge(pn, e0 + 2);
        } else {
            let [h0, h1, h2] = [0, 1, 2].map(|k| self.halfedges[e0 + k]);
            let t0 = self.add_triangle([p0, p1, pn], [h0, NONE, NONE], Some(e0));
            let t1 = self.add_triangle([p1, p2, pn], [h1, NONE, t0 as i32 + 1], None);
            let t2 = self.add_triangle([p2, p0, pn], [h2, t0 as i32 + 2, t1 as i32 + 1], None);
            self.legalize(t0);
            self.legalize(t1);
            self.legalize(t2);
        }
    }

    /// Flips half-edge `a` and its opposite when the opposite vertex lies inside the circle of
    /// `a`'s triangle, then checks the two edges the flip exposes.
    fn legalize(&mut self, a: usize) {
        let b = self.halfedges[a];
        if b < 0 {
            return;
        }
        let b = b as usize;
        let (a0, b0) = (a - a % 3, b - b % 3);
        let (al, ar) = (a0 + (a + 1) % 3, a0 + (a + 2) % 3);
        let (bl, br) = (b0 + (b + 2) % 3, b0 + (b + 1) % 3);
        let (p0, pr, pl, p1) = (
            self.triangles[ar],
            self.triangles[a],
            self.triangles[al],
            self.triangles[bl],
        );
        let point = |v: u32| self.coords[v as usize];
        if !in_circle(point(p0), point(pr), point(pl), point(p1)) {
            return;
        }
        let (hal, har, hbl, hbr) = (
            self.halfedges[al],
            self.halfedges[ar],
            self.halfedges[bl],
            self.halfedges[br],
        );
        self.unqueue(a0 / 3);
        self.unqueue(b0 / 3);
        let t0 = self.add_triangle([p0, p1, pl], [NONE, hbl, hal], Some(a0));
        let t1 = self.add_triangle([p1, p0, pr], [t0 as i32, har, hbr], Some(b0));
        self.legalize(t0 + 1);
        self.legalize(t1 + 2);
    }

    /// Inserts `pn`, which lies on half-edge `a` of the triangle being split: two triangles on
    /// the border, four with the neighbour across `a` otherwise.
    fn split_edge(&mut self, pn: u32, a: usize) {
        let a0 = a - a % 3;
        let (al, ar) = (a0 + (a + 1) % 3, a0 + (a + 2) % 3);
        let (p0, pr, pl) = (self.triangles[ar], self.triangles[a], self.triangles[al]);
        let (hal, har) = (self.halfedges[al], self.halfedges[ar]);
        let b = self.halfedges[a];
        if b < 0 {
            let t0 = self.add_triangle([pn, p0, pr], [NONE, har, NONE], Some(a0));
            let t1 = self.add_triangle([p0, pn, pl], [t0 as i32, NONE, hal], None);
            self.legalize(t0 + 1);
            self.legalize(t1 + 2);
            return;
        }
        let b = b as usize;
        let b0 = b - b % 3;
        let (bl, br) = (b0 + (b + 2) % 3, b0 + (b + 1) % 3);
        let p1 = self.triangles[bl];
        let (hbl, hbr) = (self.halfedges[bl], self.halfedges[br]);
        self.unqueue(b0 / 3);
        let t0 = self.add_triangle([p0, pr, pn], [har, NONE, NONE], Some(a0));
        let t1 = self.add_triangle([pr, p1, pn], [hbr, NONE, t0 as i32 + 1], Some(b0));
        let t2 = self.add_triangle([p1, pl, pn], [hbl, NONE, t1 as i32 + 1], None);
        let t3 = self.add_triangle([pl, p0, pn], [hal, t0 as i32 + 2, t2 as i32 + 1], None);
        self.legalize(t0);
        self.legalize(t1);
        self.legalize(t2);
        self.legalize(t3);
    }

    fn finish(self) -> Triangulation {
        Triangulation {
            max_error: self.worst_error(),
            pixels: self
                .coords
                .iter()
                .map(|p| [p[0] as u32, p[1] as u32])
                .collect(),
            triangles: self
                .triangles
                .chunks_exact(3)
                .map(|t| [t[0], t[1], t[2]])
                .collect(),
        }
    }

    // The heap.

    fn less(&self, i: usize, j: usize) -> bool {
        self.errors[self.heap[i] as usize] < self.errors[self.heap[j] as usize]
    }

    fn swap(&mut self, i: usize, j: usize) {
        self.heap.swap(i, j);
        self.heap_index[self.heap[i] as usize] = i as i32;
        self.heap_index[self.heap[j] as usize] = j as i32;
    }

    fn heap_push(&mut self, t: usize) {
        self.heap.push(t as u32);
        let i = self.heap.len() - 1;
        self.heap_index[t] = i as i32;
        self.up(i);
    }

    fn heap_pop(&mut self) -> usize {
        let last = self.heap.len() - 1;
        self.swap(0, last);
        let t = self.heap.pop().expect("a queued triangle") as usize;
        self.heap_index[t] = NONE;
        self.down(0);
        t
    }

    /// Takes triangle `t` out of the heap, or out of the pending list if not rasterised yet.
    fn unqueue(&mut self, t: usize) {
        let i = self.heap_index[t];
        if i < 0 {
            let k = self
                .pending
                .iter()
                .position(|&p| p as usize == t)
                .expect("a triangle is queued or pending");
            self.pending.swap_remove(k);
            return;
        }
        let (i, last) = (i as usize, self.heap.len() - 1);
        self.swap(i, last);
        self.heap.pop();
        self.heap_index[t] = NONE;
        if i < self.heap.len() && !self.down(i) {
            self.up(i);
        }
    }

    fn up(&mut self, mut i: usize) {
        while i > 0 {
            let parent = (i - 1) / 2;
            if !self.less(parent, i) {
                break;
            }
            self.swap(parent, i);
            i = parent;
        }
    }

    /// Sifts down; whether the element moved.
    fn down(&mut self, start: usize) -> bool {
        let mut i = start;
        loop {
            let left = 2 * i + 1;
            if left >= self.heap.len() {
                break;
            }
            let right = left + 1;
            let child = if right < self.heap.len() && self.less(left, right) {
                right
            } else {
                left
            };
            if !self.less(i, child) {
                break;
            }
            self.swap(i, child);
            i = child;
        }
        i > start
    }
}
