//! Adaptive meshes and printable solids checked by evaluations written here: the mesh's height
//! at every pixel centre from its written triangles (f64 barycentric coordinates, not the
//! mesher's integer rasteriser), edge counts, signed volumes against closed-form integrals, and
//! the 3MF read back by lib3mf and trimesh.

use std::collections::HashMap;

use microtexture::grid::Grid;
use microtexture::heightfield::Edges;
use microtexture::mesh::{AdaptiveOptions, Mesh, MeshOptions};
use microtexture::pipeline::{reconstruct, ReconstructOptions};
use microtexture::print::{solid, write_solid, PrintOptions};
use microtexture::progress::NoProgress;
use microtexture::texture::{Provenance, Texture};
use microtexture::{Capture, Error, HeightField};
use microtexture_e2e::twill_sample;

/// f32 vertex positions carry ~6·10⁻⁸ relative error; on fields a few mm across with slopes of
/// order 1 that moves the interpolated height by well under 1 nm.
const F32_SLACK_UM: f64 = 1e-3;

/// How far outside a triangle (in barycentric terms) a pixel centre on its edge may appear when
/// the vertices are read back from f32 millimetres (~10⁻⁵ px for fields of a few mm).
const BARYCENTRIC_SLACK: f64 = 1e-4;

/// A non-periodic, non-symmetric field (mm) on `w × h` pixels of `pixel_mm`.
fn field(w: usize, h: usize, pixel_mm: f64, f: impl Fn(f64, f64) -> f64) -> HeightField {
    HeightField::square(
        Grid::from_fn(w, h, |c, r| {
            let x = (c as f64 + 0.5 - w as f64 / 2.0) * pixel_mm;
            let y = (h as f64 / 2.0 - r as f64 - 0.5) * pixel_mm;
            f(x, y) as f32
        }),
        pixel_mm,
    )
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

// Printable solids.

/// A smooth, non-symmetric field with a closed-form integral over any rectangle (mm).
const A_MM: f64 = 0.02;
const K_PER_MM: f64 = 7.0;
const PHASE: f64 = 1.0;
const L_PER_MM: f64 = 5.0;
const TILT: f64 = 0.01;
const OFFSET_MM: f64 = 0.003;

fn analytic(x: f64, y: f64) -> f64 {
    A_MM * (K_PER_MM * x + PHASE).sin() * (L_PER_MM * y).cos() + TILT * x + OFFSET_MM
}

/// ∫∫ analytic over [x0, x1] × [y0, y1], mm³.
fn analytic_integral(x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let wave = A_MM * (-(K_PER_MM * x1 + PHASE).cos() + (K_PER_MM * x0 + PHASE).cos()) / K_PER_MM
        * ((L_PER_MM * y1).sin() - (L_PER_MM * y0).sin())
        / L_PER_MM;
    wave + TILT * (x1 * x1 - x0 * x0) / 2.0 * (y1 - y0) + OFFSET_MM * (x1 - x0) * (y1 - y0)
}

fn texture_of(field: HeightField) -> Texture {
    let (w, h) = (field.width(), field.height());
    let normals = field.normals(Edges::OneSided);
    Texture::new(
        field,
        normals,
        Grid::filled(w, h, [0.5; 3]),
        Provenance::new("test"),
    )
    .unwrap()
}

/// Every directed edge exactly once and its reverse exactly once: each edge in exactly two
/// triangles, which traverse it in opposite directions (closed, manifold, consistently
/// oriented); and no triangle of zero area.
fn assert_closed_and_oriented(mesh: &Mesh) {
    let mut edges: HashMap<(u32, u32), usize> = HashMap::new();
    for t in &mesh.triangles {
        for k in 0..3 {
            *edges.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
        let [p, q, r] = t.map(|v| mesh.positions_mm[v as usize].map(f64::from));
        let (u, v) = (
            [0, 1, 2].map(|k| q[k] - p[k]),
            [0, 1, 2].map(|k| r[k] - p[k]),
        );
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        assert!(
            n.iter().map(|c| c * c).sum::<f64>() > 1e-18,
            "degenerate {t:?}"
        );
    }
    for (&(p, q), &count) in &edges {
        assert_eq!(count, 1, "edge {p}→{q} used {count} times");
        assert_eq!(edges.get(&(q, p)), Some(&1), "edge {p}→{q} has no opposite");
    }
}

fn print_options(adaptive: Option<f64>) -> PrintOptions {
    PrintOptions {
        scale: 5.0,
        relief_exaggeration: 2.0,
        base_mm: 1.5,
        adaptive: adaptive.map(|max_error_um| AdaptiveOptions {
            max_error_um,
            max_triangles: None,
        }),
        smallest_feature_mm: None,
    }
}

#[test]
fn solids_are_closed_with_the_analytic_volume_and_the_scaled_extents() {
    let (w, h, pixel) = (120, 90, 0.02);
    let f = field(w, h, pixel, analytic);
    let texture = texture_of(f.clone());
    // Grid and adaptive tops; 1 µm at print scale bounds the adaptive top's volume change by
    // 1 µm × area, 0.06 % of this solid's volume.
    for adaptive in [None, Some(1.0)] {
        let options = print_options(adaptive);
        let built = solid(&texture, &options, &mut NoProgress).unwrap();
        assert_closed_and_oriented(&built.mesh);
        let (s, vertical) = (options.scale, options.scale * options.relief_exaggeration);
        // The pixel centres' rectangle, object mm.
        let (x0, x1) = (
            -(w as f64 / 2.0 - 0.5) * pixel,
            (w as f64 / 2.0 - 0.5) * pixel,
        );
        let (y0, y1) = (
            -(h as f64 / 2.0 - 0.5) * pixel,
            (h as f64 / 2.0 - 0.5) * pixel,
        );
        let (lo, hi) = f.range_mm();
        let bottom = lo as f64 * vertical - options.base_mm;
        // ∫∫ (s·e·f − bottom) dX dY over the print rectangle, X = s·x.
        let volume =
            s * s * (vertical * analytic_integral(x0, x1, y0, y1) - bottom * (x1 - x0) * (y1 - y0));
        let error = (built.volume_mm3 - volume).abs() / volume;
        eprintln!(
            "{} top: {} triangles, volume {:.4} mm³ vs analytic {volume:.4} mm³ ({:.4} %)",
            if adaptive.is_some() {
                "adaptive"
            } else {
                "grid"
            },
            built.top_triangles,
            built.volume_mm3,
            100.0 * error
        );
        assert!(built.volume_mm3 > 0.0);
        assert!(error < 1e-3, "{:.4} %", 100.0 * error);
        let extents = [
            (x1 - x0) * s,
            (y1 - y0) * s,
            (hi - lo) as f64 * vertical + options.base_mm,
        ];
        for (k, (&got, &want)) in built.extents_mm.iter().zip(&extents).enumerate() {
            assert!(
                (got - want).abs() < 1e-5 * want,
                "axis {k}: {got} vs {want}"
            );
        }
        if adaptive.is_some() {
            assert!(built.top_triangles < 2 * (w - 1) * (h - 1) / 2);
            let top = HeightField::square(
                Grid::from_fn(w, h, |c, r| f.heights_mm.row(r)[c] * vertical as f32),
                pixel * s,
            );
            let deviation = max_deviation_um(&built.mesh, built.top_triangles, &top, 1.0);
            assert!(deviation <= 1.0 + F32_SLACK_UM, "{deviation} µm");
        }
        assert_eq!(built.report["format"], "microtexture-print/1");
        assert!(
            built.report["comparison"]["parameters"]["Sq_um"]["difference_percent"]
                .as_f64()
                .is_some_and(|d| d.abs() < 1.0)
        );
    }
}

#[test]
fn the_printer_s_filter_halves_the_nozzle_wavelength_and_flattens_a_single_pixel_spike() {
    let (w, h, pixel, s) = (200, 40, 0.01, 5.0);
    // Wavelengths at print scale: the nozzle's (50 % kept at the cut-off) and four times it
    // (exp(−ln 2/16) = 95.8 % kept), ISO 16610-61.
    let nozzle_mm = 0.5;
    for (wavelength_print_mm, kept) in [
        (nozzle_mm, 0.5),
        (4.0 * nozzle_mm, (-(2f64.ln()) / 16.0).exp()),
    ] {
        let wavelength = wavelength_print_mm / s;
        let f = field(w, h, pixel, |x, _| {
            0.01 * (2.0 * std::f64::consts::PI * x / wavelength).sin()
        });
        let options = PrintOptions {
            scale: s,
            relief_exaggeration: 1.0,
            base_mm: 1.0,
            adaptive: None,
            smallest_feature_mm: Some(nozzle_mm),
        };
        let built = solid(&texture_of(f), &options, &mut NoProgress).unwrap();
        // Peak to peak of the top's middle row, away from the border, at print scale.
        let row = h / 2;
        let z: Vec<f32> = (w / 4..3 * w / 4)
            .map(|c| built.mesh.positions_mm[row * w + c][2])
            .collect();
        let spread =
            z.iter().fold(f32::MIN, |a, &b| a.max(b)) - z.iter().fold(f32::MAX, |a, &b| a.min(b));
        let ratio = spread as f64 / (0.02 * s);
        assert!(
            (ratio - kept).abs() < 0.03,
            "{wavelength_print_mm} mm: kept {ratio}, expected {kept}"
        );
    }
    let mut spike = field(60, 50, pixel, |_, _| 0.0);
    spike.heights_mm.as_mut_slice()[25 * 60 + 30] = 0.1;
    let options = PrintOptions {
        smallest_feature_mm: Some(1.0),
        adaptive: None,
        ..PrintOptions::default()
    };
    let built = solid(&texture_of(spike), &options, &mut NoProgress).unwrap();
    let top = built.mesh.positions_mm[..60 * 50].iter().map(|p| p[2]);
    let relief = top.clone().fold(f32::MIN, f32::max) - top.fold(f32::MAX, f32::min);
    assert!(
        relief < 0.05 * 0.1 * 5.0,
        "spike kept {relief} mm of {} mm",
        0.1 * 5.0
    );
}

#[test]
fn print_options_and_outputs_are_refused_with_the_option_named() {
    let texture = texture_of(field(30, 20, 0.02, analytic));
    let bad = |options: PrintOptions, name: &str| match solid(&texture, &options, &mut NoProgress) {
        Err(Error::Parameter { name: n, .. }) => assert_eq!(n, name),
        other => panic!("{name}: {other:?}"),
    };
    let d = PrintOptions::default();
    bad(PrintOptions { scale: 0.0, ..d }, "print scale");
    bad(
        PrintOptions {
            scale: f64::NAN,
            ..d
        },
        "print scale",
    );
    bad(
        PrintOptions {
            relief_exaggeration: -1.0,
            ..d
        },
        "relief exaggeration",
    );
    bad(PrintOptions { base_mm: 0.0, ..d }, "base thickness");
    bad(
        PrintOptions {
            smallest_feature_mm: Some(0.0),
            ..d
        },
        "smallest printable feature",
    );
    bad(
        PrintOptions {
            adaptive: Some(AdaptiveOptions {
                max_error_um: -1.0,
                max_triangles: None,
            }),
            ..d
        },
        "mesh error",
    );

    let built = solid(&texture, &d, &mut NoProgress).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let other = tempfile::tempdir().unwrap();
    let out = dir.path().join("solid.3mf");
    for (path, report) in [
        (dir.path().join("solid.obj"), None),
        (out.clone(), Some(other.path().join("report.json"))),
        (out.clone(), Some(dir.path().join("solid.3mf"))),
    ] {
        assert!(matches!(
            write_solid(&path, report.as_deref(), &built, false),
            Err(Error::Parameter { .. })
        ));
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "nothing written"
    );
    let report = dir.path().join("report.json");
    write_solid(&out, Some(&report), &built, false).unwrap();
    assert!(matches!(
        write_solid(&out, None, &built, false),
        Err(Error::OutputExists { .. })
    ));
    write_solid(&out, Some(&report), &built, true).unwrap();
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["report.json", "solid.3mf"],
        "no staging or lock left"
    );
}

/// lib3mf and trimesh on the written 3MF and STL: counts, unit, manifold and oriented,
/// watertight, volume and extents; printed as one JSON object.
const ORACLE: &str = r#"
import json, sys
import lib3mf, trimesh
threemf, stl = sys.argv[1], sys.argv[2]
wrapper = lib3mf.get_wrapper()
model = wrapper.CreateModel()
model.QueryReader("3mf").ReadFromFile(threemf)
objects = model.GetMeshObjects()
count = 0
while objects.MoveNext():
    count += 1
    mesh = objects.GetCurrentMeshObject()
out = {"objects": count, "unit_mm": model.GetUnit() == lib3mf.ModelUnit.MilliMeter,
       "vertices": mesh.GetVertexCount(), "triangles": mesh.GetTriangleCount(),
       "manifold_and_oriented": mesh.IsManifoldAndOriented()}
for name, path in [("threemf", threemf), ("stl", stl)]:
    t = trimesh.load(path, force="mesh")
    out[name] = {"watertight": bool(t.is_watertight), "winding": bool(t.is_winding_consistent),
                 "volume": float(t.volume), "extents": [float(e) for e in t.extents],
                 "faces": len(t.faces)}
print(json.dumps(out))
"#;

#[test]
#[ignore = "needs python lib3mf and trimesh (installed by .ci/run)"]
fn the_3mf_and_stl_read_back_by_lib3mf_and_trimesh_as_the_same_closed_solid() {
    let texture = texture_of(field(150, 100, 0.02, bumps));
    let built = solid(&texture, &PrintOptions::default(), &mut NoProgress).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (threemf, stl) = (dir.path().join("solid.3mf"), dir.path().join("solid.stl"));
    write_solid(&threemf, None, &built, false).unwrap();
    write_solid(&stl, None, &built, false).unwrap();
    let output = std::process::Command::new("python3")
        .args(["-c", ORACLE])
        .arg(&threemf)
        .arg(&stl)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let read: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(read["objects"], 1);
    assert_eq!(read["unit_mm"], true);
    assert_eq!(
        read["vertices"].as_u64(),
        Some(built.mesh.positions_mm.len() as u64)
    );
    assert_eq!(
        read["triangles"].as_u64(),
        Some(built.mesh.triangles.len() as u64)
    );
    assert_eq!(read["manifold_and_oriented"], true);
    for format in ["threemf", "stl"] {
        let r = &read[format];
        assert_eq!(r["watertight"], true, "{format}");
        assert_eq!(r["winding"], true, "{format}");
        assert_eq!(r["faces"].as_u64(), Some(built.mesh.triangles.len() as u64));
        let volume = r["volume"].as_f64().unwrap();
        assert!(
            (volume - built.volume_mm3).abs() < 1e-5 * built.volume_mm3,
            "{format}: {volume}"
        );
        for k in 0..3 {
            let e = r["extents"][k].as_f64().unwrap();
            assert!(
                (e - built.extents_mm[k]).abs() < 1e-5,
                "{format} axis {k}: {e}"
            );
        }
    }
}
