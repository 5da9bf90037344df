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
//! The result is a triangulation of the whole rectangle of pixel centres: its border consists of
//! the corner pixels and every pixel inserted on the border, so a solid's walls
//! ([`super::Mesh`]) close on exactly the border vertices the sheet has.
//!
//! Cost: each insertion rasterises the few triangles it creates, about O(N log N) pixel visits
//! for N pixels; one thread, no allocation beyond the triangle arrays.

use crate::error::{Error, Result};
use crate::grid::Grid;

/// How finely [`super::Mesh::adaptive`] approximates the height field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveOptions {
    /// Largest vertical deviation of the mesh from the field at any pixel centre, µm, in the
    /// mesh's z (after relief exaggeration); ≥ 0 (0 inserts until the mesh is exact, which on
    /// noisy data approaches the full grid).
    pub max_error_um: f64,
    /// Stop once the sheet has this many triangles (≥ 2), even above the error; `None`: no
    /// budget.
    pub max_triangles: Option<usize>,
}

impl Default for AdaptiveOptions {
    /// 1 µm, no budget: a tenth to a hundredth of the relief of a fabric or leather scan and
    /// below what photometric stereo resolves in height (a few µm at 15 µm/px), so the mesh
    /// keeps everything the reconstruction measured; and below any printer's Z resolution.
    fn default() -> Self {
        AdaptiveOptions {
            max_error_um: 1.0,
            max_triangles: None,
        }
    }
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

/// Triangulates `heights` (finite, at least 2 × 2) until no pixel centre deviates by more than
/// `tolerance` (the heights' unit) or the triangles reach `max_triangles`.
pub(crate) fn triangulate(
    heights: &Grid<f32>,
    tolerance: f64,
    max_triangles: usize,
) -> Triangulation {
    let mut delatin = Delatin::new(heights);
    while delatin.worst_error() > tolerance && delatin.triangles.len() / 3 < max_triangles {
        delatin.step();
        delatin.flush();
    }
    delatin.finish()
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

const NONE: i32 = -1;

/// The triangulation under construction: triangles as vertex triples with, per half-edge, the
/// opposite half-edge (`NONE` on the border); half-edge `3t + k` runs from vertex k to k + 1 of
/// triangle t.
struct Delatin<'a> {
    heights: &'a [f32],
    width: usize,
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
    fn new(heights: &'a Grid<f32>) -> Delatin<'a> {
        let (w, h) = (heights.width() as i64, heights.height() as i64);
        let mut d = Delatin {
            heights: heights.as_slice(),
            width: heights.width(),
            coords: Vec::new(),
            triangles: Vec::new(),
            halfedges: Vec::new(),
            candidates: Vec::new(),
            errors: Vec::new(),
            heap_index: Vec::new(),
            heap: Vec::new(),
            pending: Vec::new(),
        };
        let p0 = d.add_point([0, 0]);
        let p1 = d.add_point([w - 1, 0]);
        let p2 = d.add_point([0, h - 1]);
        let p3 = d.add_point([w - 1, h - 1]);
        let t0 = d.add_triangle([p3, p0, p2], [NONE; 3], None);
        d.add_triangle([p0, p3, p1], [t0 as i32, NONE, NONE], None);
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
    /// (0 when it is a vertex). Scans the bounding box row by row with incremental edge
    /// functions, starting each row at the first pixel inside and stopping at the last.
    fn find_candidate(&self, p0: [i64; 2], p1: [i64; 2], p2: [i64; 2]) -> ([i64; 2], f64) {
        let min = [0, 1].map(|k| p0[k].min(p1[k]).min(p2[k]));
        let max = [0, 1].map(|k| p0[k].max(p1[k]).max(p2[k]));
        // Edge functions at the box's corner and their steps along x and y.
        let mut w00 = orient(p1, p2, min);
        let mut w01 = orient(p2, p0, min);
        let mut w02 = orient(p0, p1, min);
        let (a01, b01) = (p1[1] - p0[1], p0[0] - p1[0]);
        let (a12, b12) = (p2[1] - p1[1], p1[0] - p2[0]);
        let (a20, b20) = (p0[1] - p2[1], p2[0] - p0[0]);
        let area = orient(p0, p1, p2) as f64;
        let [z0, z1, z2] = [p0, p1, p2].map(|p| self.height(p) / area);
        let mut worst = (p0, 0.0f64);
        for y in min[1]..=max[1] {
            let mut dx = 0;
            for (w, a) in [(w00, a12), (w01, a20), (w02, a01)] {
                if w < 0 && a > 0 {
                    dx = dx.max((-w + a - 1) / a);
                }
            }
            let (mut w0, mut w1, mut w2) = (w00 + a12 * dx, w01 + a20 * dx, w02 + a01 * dx);
            let row = &self.heights[y as usize * self.width..(y as usize + 1) * self.width];
            let mut was_inside = false;
            for x in min[0] + dx..=max[0] {
                if w0 >= 0 && w1 >= 0 && w2 >= 0 {
                    was_inside = true;
                    let z = z0 * w0 as f64 + z1 * w1 as f64 + z2 * w2 as f64;
                    let dz = (z - row[x as usize] as f64).abs();
                    if dz > worst.1 {
                        worst = ([x, y], dz);
                    }
                } else if was_inside {
                    break;
                }
                w0 += a12;
                w1 += a20;
                w2 += a01;
            }
            w00 += b12;
            w01 += b20;
            w02 += b01;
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
