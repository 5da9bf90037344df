//! Adaptive meshes and printable solids checked by evaluations written here: the mesh's height
//! at every pixel centre from its written triangles (f64 barycentric coordinates, not the
//! mesher's integer rasteriser), edge counts, signed volumes against closed-form integrals, and
//! the 3MF read back by lib3mf and trimesh.

use microtexture::grid::Grid;
use microtexture::mesh::{AdaptiveOptions, Mesh, MeshOptions};
use microtexture::pipeline::{reconstruct, ReconstructOptions};
use microtexture::progress::NoProgress;
use microtexture::{Capture, HeightField};
use microtexture_e2e::twill_sample;

/// f32 vertex positions carry ~6·10⁻⁸ relative error; on fields a few mm across with slopes of
/// order 1 that moves the interpolated height by well under 1 nm.
const F32_SLACK_UM: f64 = 1e-3;

/// How far outside a triangle (in barycentric terms) a pixel centre on its edge may appear when
/// the vertices are read back from f32 millimetres (~10⁻⁵ px for fields of a few mm).
const BARYCENTRIC_SLACK: f64 = 1e-4;

/// A non-periodic, non-symmetric field (mm) on `w × h` pixels of `pixel_mm`.
fn field(w: usize, h: usize, pixel_mm: f64, f: impl Fn(f64, f64) -> f64) -> HeightField {
    HeightField {
        heights_mm: Grid::from_fn(w, h, |c, r| {
            let x = (c as f64 + 0.5 - w as f64 / 2.0) * pixel_mm;
            let y = (h as f64 / 2.0 - r as f64 - 0.5) * pixel_mm;
            f(x, y) as f32
        }),
        pixel_size_mm: pixel_mm,
    }
}

fn bumps(x: f64, y: f64) -> f64 {
    0.02 * (7.0 * x + 1.0).sin() * (5.0 * y - 0.3).cos() + 0.004 * x * x + 0.01 * (23.0 * y).sin()
}

/// The largest |mesh − field| over every pixel centre, µm, evaluating the first `sheet`
/// triangles of `mesh` at each pixel of their bounding boxes; panics if a pixel centre is in no
/// triangle.
fn max_deviation_um(mesh: &Mesh, sheet: usize, field: &HeightField, exaggeration: f64) -> f64 {
    let (w, h) = (field.width(), field.height());
    let pixel = field.pixel_size_mm;
    let to_pixel = |p: [f32; 3]| {
        [
            p[0] as f64 / pixel + w as f64 / 2.0 - 0.5,
            h as f64 / 2.0 - 0.5 - p[1] as f64 / pixel,
            p[2] as f64,
        ]
    };
    let mut covered = vec![false; w * h];
    let mut worst = 0f64;
    for t in &mesh.triangles[..sheet] {
        let [a, b, c] = t.map(|v| to_pixel(mesh.positions_mm[v as usize]));
        let det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        assert!(det.abs() > 1e-9, "degenerate sheet triangle {t:?}");
        let lo = |k: usize| a[k].min(b[k]).min(c[k]).floor().max(0.0) as usize;
        let hi = |k: usize, n: usize| (a[k].max(b[k]).max(c[k]).ceil() as usize).min(n - 1);
        for row in lo(1)..=hi(1, h) {
            for col in lo(0)..=hi(0, w) {
                let (x, y) = (col as f64, row as f64);
                let l1 = ((x - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (y - a[1])) / det;
                let l2 = ((b[0] - a[0]) * (y - a[1]) - (x - a[0]) * (b[1] - a[1])) / det;
                let l0 = 1.0 - l1 - l2;
                if l0 < -BARYCENTRIC_SLACK || l1 < -BARYCENTRIC_SLACK || l2 < -BARYCENTRIC_SLACK {
                    continue;
                }
                let z = l0 * a[2] + l1 * b[2] + l2 * c[2];
                let truth = field.heights_mm.row(row)[col] as f64 * exaggeration;
                covered[row * w + col] = true;
                worst = worst.max((z - truth).abs() * 1e3);
            }
        }
    }
    if let Some(i) = covered.iter().position(|&c| !c) {
        panic!("pixel ({}, {}) is in no triangle", i % w, i / w);
    }
    worst
}

fn adaptive(field: &HeightField, max_error_um: f64, budget: Option<usize>) -> (Mesh, f64) {
    let options = AdaptiveOptions {
        max_error_um,
        max_triangles: budget,
    };
    Mesh::adaptive(field, None, &MeshOptions::default(), &options).unwrap()
}

#[test]
fn adaptive_mesh_of_the_twill_is_within_1_um_at_every_pixel_with_under_15_percent_of_the_triangles()
{
    let capture = Capture::open(&twill_sample()).unwrap();
    let reconstruction =
        reconstruct(&capture, &ReconstructOptions::default(), &mut NoProgress).unwrap();
    let field = reconstruction.texture.height_field();
    let (mesh, reported_um) = adaptive(field, 1.0, None);
    let deviation = max_deviation_um(&mesh, mesh.triangles.len(), field, 1.0);
    assert!(deviation <= 1.0 + F32_SLACK_UM, "{deviation} µm");
    assert!(reported_um <= 1.0 && (deviation - reported_um).abs() <= F32_SLACK_UM);
    let (w, h) = (field.width(), field.height());
    let grid_triangles = 2 * (w - 1) * (h - 1);
    let ratio = mesh.triangles.len() as f64 / grid_triangles as f64;
    eprintln!(
        "twill {w}×{h}: {} of {grid_triangles} grid triangles ({:.1} %), max deviation {deviation:.4} µm",
        mesh.triangles.len(),
        100.0 * ratio
    );
    assert!(ratio <= 0.15, "{:.1} % of the grid", 100.0 * ratio);
}

#[test]
fn adaptive_mesh_honours_every_tolerance_and_is_exact_at_zero() {
    let f = field(97, 61, 0.02, bumps);
    let mut previous = 0;
    for tolerance_um in [20.0, 5.0, 1.0, 0.1, 0.0] {
        let (mesh, reported) = adaptive(&f, tolerance_um, None);
        let deviation = max_deviation_um(&mesh, mesh.triangles.len(), &f, 1.0);
        assert!(
            deviation <= tolerance_um + F32_SLACK_UM,
            "{deviation} µm at a tolerance of {tolerance_um} µm"
        );
        assert!(reported <= tolerance_um);
        // Counter-clockwise from +z.
        for t in &mesh.triangles {
            let [p, q, r] = t.map(|v| mesh.positions_mm[v as usize]);
            let area = (q[0] - p[0]) as f64 * (r[1] - p[1]) as f64
                - (r[0] - p[0]) as f64 * (q[1] - p[1]) as f64;
            assert!(area > 0.0);
        }
        // The same greedy sequence, continued further.
        assert!(mesh.triangles.len() >= previous);
        previous = mesh.triangles.len();
    }
    assert!(previous <= 2 * 96 * 60, "never more than the grid");
    assert!(adaptive(&f, 20.0, None).0.triangles.len() < previous / 4);
}

#[test]
fn adaptive_mesh_stops_at_the_triangle_budget_and_reports_what_is_left() {
    let f = field(80, 50, 0.02, bumps);
    for budget in [2, 3, 50, 500] {
        let (mesh, reported) = adaptive(&f, 0.0, Some(budget));
        // An insertion adds up to two triangles.
        assert!(mesh.triangles.len() <= budget + 1, "{budget}");
        let deviation = max_deviation_um(&mesh, mesh.triangles.len(), &f, 1.0);
        assert!(
            (deviation - reported).abs() <= F32_SLACK_UM,
            "{deviation} vs {reported}"
        );
    }
    // Exaggeration scales the tolerance into the field's units.
    let (mesh, _) = Mesh::adaptive(
        &f,
        None,
        &MeshOptions {
            relief_exaggeration: 4.0,
            ..MeshOptions::default()
        },
        &AdaptiveOptions {
            max_error_um: 2.0,
            max_triangles: None,
        },
    )
    .unwrap();
    let deviation = max_deviation_um(&mesh, mesh.triangles.len(), &f, 4.0);
    assert!(deviation <= 2.0 + F32_SLACK_UM, "{deviation}");
}
