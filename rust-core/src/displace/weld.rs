//! Welding: vertices at exactly the same position (bit for bit, with −0 taken as 0) become one,
//! the first of them in the design's order giving the welded vertex its number; vertices no
//! triangle uses are dropped, and so are triangles two of whose corners weld into one (they
//! have no area). Exact equality rather than a tolerance: coincident copies of one point — a
//! box's per-face vertices, an STL's per-facet corners, a UV seam's two copies — are the same
//! numbers in every format this module reads, while a tolerance would also merge distinct
//! vertices of a fine mesh. Texture coordinates move from the vertices to the triangle corners,
//! so a welded vertex keeps every UV it had.

use std::collections::HashMap;

use super::TargetMesh;
use crate::error::{reserve_working_memory, Error, Result};

/// A welded triangle surface in mm: what refinement, mapping and sampling work on.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Surface {
    /// Vertex positions, mm.
    pub positions_mm: Vec<[f64; 3]>,
    /// Vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// Texture coordinates of each triangle's corners; empty when not kept.
    pub corner_uvs: Vec<[[f64; 2]; 3]>,
    /// For each triangle, the welded design's triangle it lies in.
    pub parents: Vec<u32>,
}

/// Bytes per input vertex and triangle the weld holds at once, about.
const WELD_BYTES_PER_ELEMENT: usize = 160;

/// Largest coordinate of a design in mm (a thousand kilometres): squared edge lengths stay
/// finite.
const MAX_COORDINATE_MM: f64 = 1e9;

/// Welds `target` (module doc), scaling its coordinates by `unit_mm` into mm; keeps the corners'
/// texture coordinates when `keep_uvs`.
pub fn weld(target: &TargetMesh, unit_mm: f64, keep_uvs: bool) -> Result<Surface> {
    reserve_working_memory(
        "welding the design",
        (target.positions.len() + target.triangles.len()).saturating_mul(WELD_BYTES_PER_ELEMENT),
    )?;
    let key = |p: &[f64; 3]| p.map(|c| (c + 0.0).to_bits());
    let mut first_at: HashMap<[u64; 3], u32> = HashMap::with_capacity(target.positions.len());
    let mut welded = vec![u32::MAX; target.positions.len()];
    let mut positions_mm = Vec::new();
    for tri in &target.triangles {
        for &v in tri {
            let slot = &mut welded[v as usize];
            if *slot == u32::MAX {
                let p = target.positions[v as usize];
                *slot = *first_at.entry(key(&p)).or_insert_with(|| {
                    positions_mm.push(p.map(|c| c * unit_mm));
                    (positions_mm.len() - 1) as u32
                });
            }
        }
    }
    let beyond = |p: &&[f64; 3]| p.iter().any(|c| c.is_nan() || c.abs() > MAX_COORDINATE_MM);
    if let Some(p) = positions_mm.iter().find(beyond) {
        return Err(Error::parameter(
            "unit_mm",
            format!(
                "{unit_mm} mm per design unit puts a vertex at {p:?} mm; the design's \
                 coordinates times the unit must be within ±{MAX_COORDINATE_MM:e} mm"
            ),
        ));
    }
    let mut surface = Surface {
        positions_mm,
        ..Surface::default()
    };
    for tri in &target.triangles {
        let [a, b, c] = tri.map(|v| welded[v as usize]);
        if a == b || b == c || c == a {
            continue;
        }
        surface.triangles.push([a, b, c]);
        surface.parents.push(surface.parents.len() as u32);
        if let (true, Some(uvs)) = (keep_uvs, &target.uvs) {
            surface.corner_uvs.push(tri.map(|v| uvs[v as usize]));
        }
    }
    Ok(surface)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coincident_vertices_weld_and_keep_their_uvs_on_the_corners() {
        // Two triangles of a square, each with its own vertices and a UV seam along the diagonal.
        let target = TargetMesh {
            positions: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [-0.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
                [5.0, 5.0, 5.0], // unused
            ],
            triangles: vec![[0, 1, 2], [3, 4, 5], [0, 3, 1]],
            uvs: Some(vec![
                [0.0, 0.0],
                [1.0, 0.0],
                [1.0, 1.0],
                [0.5, 0.5],
                [0.7, 0.7],
                [0.0, 1.0],
                [9.0, 9.0],
            ]),
        };
        let s = weld(&target, 2.0, true).unwrap();
        assert_eq!(s.positions_mm.len(), 4);
        assert_eq!(
            s.triangles,
            vec![[0, 1, 2], [0, 2, 3]],
            "the collapsed one is dropped"
        );
        assert_eq!(s.positions_mm[3], [0.0, 2.0, 0.0], "scaled to mm");
        assert_eq!(s.corner_uvs[1], [[0.5, 0.5], [0.7, 0.7], [0.0, 1.0]]);
        assert_eq!(s.parents, vec![0, 1]);
        assert!(weld(&target, 1.0, false).unwrap().corner_uvs.is_empty());
        let overflow = weld(&target, f64::MAX, false).unwrap_err().to_string();
        assert!(overflow.contains("unit_mm"), "{overflow}");
    }
}
