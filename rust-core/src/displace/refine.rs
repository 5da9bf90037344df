//! Conforming refinement by longest-edge bisection (M.-C. Rivara, "Mesh refinement processes
//! based on the generalized bisection of simplices", SIAM J. Numer. Anal. 21, 1984; the
//! "4T-LE" partition): in each pass the edges longer than the pass's threshold are marked, and
//! so — repeated until nothing changes — is the longest edge of every triangle with a marked
//! edge. Each triangle is then bisected at the midpoint of its longest edge, and the children
//! bisected again at the midpoints of its other marked edges (2, 3 or 4 children). Every marked
//! edge gets one midpoint shared by both its triangles, so no T-junction can appear: a closed,
//! consistently oriented mesh stays closed and consistently oriented (children keep their
//! parent's winding), and new vertices lie on the original flat faces. Longest-edge bisection
//! keeps the smallest angle above half the smallest original one (Rivara), so repeated passes do
//! not produce slivers.
//!
//! Ties between equally long edges are broken by their vertex numbers, so every triangle sharing
//! an edge agrees on the order, and the result is deterministic. The threshold of a pass is
//! `max(target, longest / √2)`: the longest edges go first, so the mesh is refined about evenly.
//! The triangles a pass would make are counted exactly before anything is allocated; when they
//! would exceed the face budget, the last pass splits only the longest edges, its threshold
//! bisected up to the budget, and the refinement stops. Corner texture coordinates are interpolated at
//! the midpoints within each triangle, so the two sides of a UV seam each keep their own.

use rayon::prelude::*;

use super::weld::Surface;
use crate::error::{reserve_working_memory, Error, Result};
use crate::progress::Progress;

/// How much the threshold drops per pass, relative to the longest edge.
const PASS_FRACTION: f64 = std::f64::consts::FRAC_1_SQRT_2;

/// Bisections of the last pass's threshold when the budget stops the refinement.
const BUDGET_BISECTIONS: usize = 12;

/// Peak bytes per face of a pass (edge table, the old and the new surface) and of the sampling
/// after it, about.
pub const BYTES_PER_FACE: usize = 256;

/// What [`refine`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refinement {
    /// Passes run.
    pub passes: usize,
    /// The longest edge at the end, mm.
    pub longest_edge_mm: f64,
    /// Whether the face budget stopped it before every edge reached the target.
    pub stopped_at_face_budget: bool,
}

/// The unique edges of a triangle list.
struct Edges {
    /// Vertex pair of each edge, smaller first.
    ends: Vec<[u32; 2]>,
    /// Edge of each corner `3·t + k` (from corner k to corner k + 1).
    of_corner: Vec<u32>,
    /// Corners sorted by edge; edge `e`'s are `corners[first[e]..first[e + 1]]`.
    corners: Vec<u32>,
    first: Vec<u32>,
}

impl Edges {
    fn of(triangles: &[[u32; 3]]) -> Edges {
        let mut keyed: Vec<(u64, u32)> = triangles
            .par_iter()
            .enumerate()
            .flat_map_iter(|(t, tri)| {
                (0..3).map(move |k| {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    let key = ((a.min(b) as u64) << 32) | a.max(b) as u64;
                    (key, (3 * t + k) as u32)
                })
            })
            .collect();
        keyed.par_sort_unstable();
        let mut edges = Edges {
            ends: Vec::new(),
            of_corner: vec![0; keyed.len()],
            corners: Vec::with_capacity(keyed.len()),
            first: Vec::new(),
        };
        let mut previous = None;
        for &(key, corner) in &keyed {
            if previous != Some(key) {
                edges.first.push(edges.corners.len() as u32);
                edges.ends.push([(key >> 32) as u32, key as u32]);
                previous = Some(key);
            }
            edges.of_corner[corner as usize] = (edges.ends.len() - 1) as u32;
            edges.corners.push(corner);
        }
        edges.first.push(edges.corners.len() as u32);
        edges
    }

    fn triangles_of(&self, e: usize) -> impl Iterator<Item = usize> + '_ {
        self.corners[self.first[e] as usize..self.first[e + 1] as usize]
            .iter()
            .map(|&c| c as usize / 3)
    }
}

/// Refines `surface` in place until no edge is longer than `target_edge_mm` or the next pass
/// would make more than `max_faces` triangles (module doc). Reports each pass; `false`
/// cancels.
pub fn refine(
    surface: &mut Surface,
    target_edge_mm: f64,
    max_faces: usize,
    progress: &mut dyn Progress,
) -> Result<Refinement> {
    let mut passes = 0;
    let mut budget_reached = false;
    loop {
        let edges = Edges::of(&surface.triangles);
        let length2: Vec<f64> = edges
            .ends
            .par_iter()
            .map(|&[a, b]| {
                let (p, q) = (
                    surface.positions_mm[a as usize],
                    surface.positions_mm[b as usize],
                );
                (0..3).map(|k| (p[k] - q[k]).powi(2)).sum()
            })
            .collect();
        let longest_edge_mm = length2.iter().fold(0.0f64, |m, &l| m.max(l)).sqrt();
        let done = |stopped_at_face_budget| {
            Ok(Refinement {
                passes,
                longest_edge_mm,
                stopped_at_face_budget,
            })
        };
        if budget_reached || longest_edge_mm <= target_edge_mm {
            return done(budget_reached);
        }
        // Passes left if every one shrinks the longest edge by PASS_FRACTION.
        let left = (longest_edge_mm / target_edge_mm).ln() / PASS_FRACTION.recip().ln();
        if !progress.report(passes as f64 / (passes as f64 + left.max(1.0)), "refine") {
            return Err(Error::Cancelled);
        }
        let longest = longest_corners(&surface.triangles, &edges, &length2);
        let marked_with_faces = |threshold2: f64| {
            let marked = mark(&edges, &length2, threshold2, &surface.triangles, &longest);
            let faces: usize = (0..surface.triangles.len())
                .into_par_iter()
                .map(|t| {
                    1 + (0..3)
                        .filter(|&k| marked[edges.of_corner[3 * t + k] as usize])
                        .count()
                })
                .sum();
            (marked, faces)
        };
        let threshold2 = target_edge_mm.max(longest_edge_mm * PASS_FRACTION).powi(2);
        let (mut marked, mut faces) = marked_with_faces(threshold2);
        if faces > max_faces {
            // The last pass: only the longest edges, as many as the budget allows (the
            // threshold bisected between this pass's and the longest edge).
            let (mut over, mut within) = (threshold2, longest_edge_mm.powi(2));
            let mut best = None;
            for _ in 0..BUDGET_BISECTIONS {
                let middle = 0.5 * (over + within);
                let (m, f) = marked_with_faces(middle);
                if f <= max_faces {
                    within = middle;
                    best = Some((m, f));
                } else {
                    over = middle;
                }
            }
            match best {
                Some((m, f)) if f > surface.triangles.len() => (marked, faces) = (m, f),
                _ => return done(true),
            }
            budget_reached = true;
        }
        if faces == surface.triangles.len() {
            // Nothing to split (edges longer than the target that no threshold marks).
            return done(false);
        }
        reserve_working_memory("the refined mesh", faces.saturating_mul(BYTES_PER_FACE))?;
        split(surface, &edges, &marked, &longest, faces);
        passes += 1;
    }
}

/// The corner (0, 1, 2) starting each triangle's longest edge, ties broken by vertex numbers.
fn longest_corners(triangles: &[[u32; 3]], edges: &Edges, length2: &[f64]) -> Vec<u8> {
    (0..triangles.len())
        .into_par_iter()
        .map(|t| {
            let rank = |k: usize| {
                let e = edges.of_corner[3 * t + k] as usize;
                (length2[e], edges.ends[e])
            };
            (0..3)
                .max_by(|&i, &j| {
                    let (a, b) = (rank(i), rank(j));
                    a.0.total_cmp(&b.0).then(a.1.cmp(&b.1))
                })
                .expect("three corners") as u8
        })
        .collect()
}

/// Edges longer than the threshold, closed under "a triangle with a marked edge has its longest
/// edge marked".
fn mark(
    edges: &Edges,
    length2: &[f64],
    threshold2: f64,
    triangles: &[[u32; 3]],
    longest: &[u8],
) -> Vec<bool> {
    let mut marked: Vec<bool> = length2.par_iter().map(|&l| l > threshold2).collect();
    let longest_edge = |t: usize| edges.of_corner[3 * t + longest[t] as usize] as usize;
    let mut pending: Vec<usize> = (0..triangles.len())
        .into_par_iter()
        .filter(|&t| {
            (0..3).any(|k| marked[edges.of_corner[3 * t + k] as usize]) && !marked[longest_edge(t)]
        })
        .collect();
    while let Some(t) = pending.pop() {
        let e = longest_edge(t);
        if marked[e] {
            continue;
        }
        marked[e] = true;
        pending.extend(edges.triangles_of(e).filter(|&n| !marked[longest_edge(n)]));
    }
    marked
}

/// Splits every triangle at its marked edges' midpoints (module doc) into `faces` triangles.
fn split(surface: &mut Surface, edges: &Edges, marked: &[bool], longest: &[u8], faces: usize) {
    let mut midpoint = vec![u32::MAX; edges.ends.len()];
    for (e, &[a, b]) in edges.ends.iter().enumerate() {
        if marked[e] {
            midpoint[e] = surface.positions_mm.len() as u32;
            let (p, q) = (
                surface.positions_mm[a as usize],
                surface.positions_mm[b as usize],
            );
            surface
                .positions_mm
                .push([0, 1, 2].map(|k| 0.5 * (p[k] + q[k])));
        }
    }
    let with_uvs = !surface.corner_uvs.is_empty();
    let mut triangles = Vec::with_capacity(faces);
    let mut corner_uvs = Vec::with_capacity(if with_uvs { faces } else { 0 });
    let mut parents = Vec::with_capacity(faces);
    for (t, tri) in surface.triangles.iter().enumerate() {
        let uv = if with_uvs {
            surface.corner_uvs[t]
        } else {
            [[0.0; 2]; 3]
        };
        let mid = [0, 1, 2].map(|k| {
            let m = midpoint[edges.of_corner[3 * t + k] as usize];
            (m != u32::MAX).then_some(m)
        });
        bisect(
            *tri,
            uv,
            mid,
            longest[t] as usize,
            &mut |child, child_uv| {
                triangles.push(child);
                if with_uvs {
                    corner_uvs.push(child_uv);
                }
                parents.push(surface.parents[t]);
            },
        );
    }
    surface.triangles = triangles;
    surface.corner_uvs = corner_uvs;
    surface.parents = parents;
}

/// The children of triangle `v` (corner UVs `uv`) whose edge k (corner k → k + 1) has midpoint
/// vertex `mid[k]` if marked; `longest` is the corner starting the longest edge, marked whenever
/// any edge is.
fn bisect(
    v: [u32; 3],
    uv: [[f64; 2]; 3],
    mid: [Option<u32>; 3],
    longest: usize,
    emit: &mut impl FnMut([u32; 3], [[f64; 2]; 3]),
) {
    let r = longest;
    let corner = |k: usize| (v[(r + k) % 3], uv[(r + k) % 3]);
    let edge_mid = |k: usize| mid[(r + k) % 3];
    let (a, b, c) = (corner(0), corner(1), corner(2));
    let Some(m) = edge_mid(0) else {
        debug_assert!(mid.iter().all(Option::is_none), "longest edge marked first");
        emit(v, uv);
        return;
    };
    let half = |p: [f64; 2], q: [f64; 2]| [0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])];
    let m = (m, half(a.1, b.1));
    let mut out = |p: (u32, [f64; 2]), q: (u32, [f64; 2]), s: (u32, [f64; 2])| {
        emit([p.0, q.0, s.0], [p.1, q.1, s.1])
    };
    // Left child (a, m, c) holds edge c → a; right child (m, b, c) holds edge b → c.
    match edge_mid(2) {
        Some(m2) => {
            let m2 = (m2, half(c.1, a.1));
            out(a, m, m2);
            out(m, c, m2);
        }
        None => out(a, m, c),
    }
    match edge_mid(1) {
        Some(m1) => {
            let m1 = (m1, half(b.1, c.1));
            out(m, b, m1);
            out(m, m1, c);
        }
        None => out(m, b, c),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::NoProgress;
    use std::collections::HashMap;

    fn area2(s: &Surface, t: [u32; 3]) -> [f64; 3] {
        let [p, q, r] = t.map(|v| s.positions_mm[v as usize]);
        let (u, v) = (
            [0, 1, 2].map(|k| q[k] - p[k]),
            [0, 1, 2].map(|k| r[k] - p[k]),
        );
        [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ]
    }

    /// A tetrahedron, outward, with UVs on its corners.
    fn tetrahedron() -> Surface {
        Surface {
            positions_mm: vec![
                [0.0, 0.0, 0.0],
                [3.0, 0.2, 0.0],
                [0.4, 2.0, 0.1],
                [0.5, 0.7, 2.5],
            ],
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            corner_uvs: vec![[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]; 4],
            parents: vec![0, 1, 2, 3],
        }
    }

    #[test]
    fn refined_tetrahedron_is_closed_oriented_and_keeps_its_faces() {
        let mut s = tetrahedron();
        let before: Vec<[f64; 3]> = s.triangles.iter().map(|&t| area2(&s, t)).collect();
        let r = refine(&mut s, 0.3, 1 << 20, &mut NoProgress).unwrap();
        assert!(!r.stopped_at_face_budget && r.longest_edge_mm <= 0.3);
        assert!(r.passes > 3);
        // Every directed edge once and its reverse once: no T-junction, one orientation.
        let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
        for t in &s.triangles {
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &n) in &directed {
            assert_eq!(n, 1);
            assert_eq!(directed.get(&(b, a)), Some(&1));
        }
        // Children tile their parent: same plane, same winding, areas summing to the parent's.
        let mut sums = [[0.0f64; 3]; 4];
        for (t, &tri) in s.triangles.iter().enumerate() {
            let a = area2(&s, tri);
            let parent = s.parents[t] as usize;
            let dot: f64 = (0..3).map(|k| a[k] * before[parent][k]).sum();
            assert!(dot > 0.0, "child turned over");
            for k in 0..3 {
                sums[parent][k] += a[k];
            }
        }
        for (sum, whole) in sums.iter().zip(&before) {
            for k in 0..3 {
                assert!(
                    (sum[k] - whole[k]).abs() < 1e-9 * whole.iter().map(|c| c.abs()).sum::<f64>()
                );
            }
        }
        // Corner UVs stay the affine image of the positions within each parent face: a parent's
        // corners carry (0, 0), (1, 0), (0, 1), so a point's UV is its barycentric (b1, b2).
        let original = tetrahedron();
        for (t, tri) in s.triangles.iter().enumerate() {
            let [p0, p1, p2] = original.triangles[s.parents[t] as usize]
                .map(|v| original.positions_mm[v as usize]);
            let (e1, e2) = (
                [0, 1, 2].map(|k| p1[k] - p0[k]),
                [0, 1, 2].map(|k| p2[k] - p0[k]),
            );
            let dot = |u: [f64; 3], v: [f64; 3]| (0..3).map(|k| u[k] * v[k]).sum::<f64>();
            let (a, b, c) = (dot(e1, e1), dot(e1, e2), dot(e2, e2));
            for (k, &v) in tri.iter().enumerate() {
                let p = s.positions_mm[v as usize];
                let d = [0, 1, 2].map(|k| p[k] - p0[k]);
                let (x, y) = (dot(d, e1), dot(d, e2));
                let det = a * c - b * b;
                let bary = [(c * x - b * y) / det, (a * y - b * x) / det];
                let uv = s.corner_uvs[t][k];
                assert!((uv[0] - bary[0]).abs() < 1e-12 && (uv[1] - bary[1]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_budget_stops_the_refinement_close_below_it() {
        for budget in [500, 4321, 20_000] {
            let mut s = tetrahedron();
            let r = refine(&mut s, 0.001, budget, &mut NoProgress).unwrap();
            assert!(r.stopped_at_face_budget);
            let faces = s.triangles.len();
            assert!(
                faces <= budget && faces as f64 > 0.8 * budget as f64,
                "{faces} of {budget}"
            );
            assert!(r.longest_edge_mm > 0.001);
        }
    }
}
