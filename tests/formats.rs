//! Other instruments' files (`microtexture::formats`), judged on real files of confocal
//! microscopes, interferometers and MountainsMap (`../shared/data/instruments/`): each reads
//! with the grid, spacings and RMS height the upstream projects' tests assert, and with every
//! height equal to what an independent reader (`tests/oracles/read_topography.py`: Python's
//! zipfile, ElementTree and numpy, surfalize where it reads the format) finds; X3P and SDF
//! written by the library read back bit for bit, and the X3P it writes is read by surfalize and
//! by that oracle; the ISO 25178 parameters of the files, with their non-measured points and
//! (thinned) with non-square pixels, agree with surfalize's
//! (`tests/oracles/iso_parameters.py`).

use std::path::{Path, PathBuf};
use std::process::Command;

use microtexture::analysis::filter::{remove_form, Form};
use microtexture::analysis::{analyze_height, AnalysisOptions};
use microtexture::fill::laplace_fill;
use microtexture::formats::source::height_field;
use microtexture::formats::{self, sdf, x3p, InstrumentFormat, ReadLimits, Topography};
use microtexture::HeightField;
use microtexture_e2e::{shared_data, workspace};
use serde_json::Value;

fn instruments() -> PathBuf {
    shared_data()
        .expect("../shared is needed by this test")
        .join("data/instruments")
}

fn read(name: &str) -> Topography {
    let path = instruments().join(name);
    formats::read_topography(&path, &ReadLimits::default())
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// `(width, height, dx_m, dy_m, heights)` of `path` as the Python oracle reads it.
fn oracle(path: &Path) -> (usize, usize, f64, f64, Vec<f64>) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("heights.f64");
    let run = Command::new("python3")
        .arg(workspace().join("tests/oracles/read_topography.py"))
        .arg(path)
        .arg(&out)
        .output()
        .expect("python3");
    assert!(
        run.status.success(),
        "oracle on {}: {}",
        path.display(),
        String::from_utf8_lossy(&run.stderr)
    );
    let info: Value = serde_json::from_slice(&run.stdout).unwrap();
    let heights = std::fs::read(&out)
        .unwrap()
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    (
        info["width"].as_u64().unwrap() as usize,
        info["height"].as_u64().unwrap() as usize,
        info["dx_m"].as_f64().unwrap(),
        info["dy_m"].as_f64().unwrap(),
        heights,
    )
}

fn close(a: f64, b: f64, relative: f64) -> bool {
    (a - b).abs() <= relative * a.abs().max(b.abs())
}

/// Every height of `ours` is the oracle's (NaN where it is NaN) within `relative`, and so are
/// the grid and the spacings.
fn agrees_with_oracle(path: &Path, ours: &Topography, relative: f64) {
    let (w, h, dx, dy, heights) = oracle(path);
    assert_eq!(ours.size(), (w, h), "{}", path.display());
    assert!(
        close(ours.dx_m, dx, 1e-12) && close(ours.dy_m, dy, 1e-12),
        "{}: spacing {} × {} vs {dx} × {dy}",
        path.display(),
        ours.dx_m,
        ours.dy_m
    );
    let mut mismatches = 0;
    for (i, (a, b)) in ours.heights_m.as_slice().iter().zip(&heights).enumerate() {
        let same = (a.is_nan() && b.is_nan()) || close(*a, *b, relative);
        if !same {
            if mismatches < 5 {
                eprintln!(
                    "{}: point {i} (column {}, row {}): {a} vs oracle {b}",
                    path.display(),
                    i % w,
                    i / w
                );
            }
            mismatches += 1;
        }
    }
    assert_eq!(
        mismatches,
        0,
        "{}: heights differ from the oracle's",
        path.display()
    );
}

fn same_bits(a: &Topography, b: &Topography) {
    assert_eq!(a.size(), b.size());
    assert_eq!(a.dx_m.to_bits(), b.dx_m.to_bits());
    assert_eq!(a.dy_m.to_bits(), b.dy_m.to_bits());
    for (x, y) in a.heights_m.as_slice().iter().zip(b.heights_m.as_slice()) {
        assert!(
            x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
            "{x} vs {y}"
        );
    }
}

#[test]
#[ignore = "needs ../shared (data/instruments) and python3 with numpy and surfalize"]
fn the_nested_x3p_of_a_sensofar_confocal_reads_with_its_grid_and_non_measured_points() {
    let land = read("sample-land.x3p");
    assert_eq!(land.size(), (918, 256));
    assert_eq!((land.dx_m, land.dy_m), (2.58e-6, 2.58e-6));
    // 10.8 % non-measured points (the README of the data); the oracle counts the NaNs.
    assert!(
        (land.non_measured_share() - 0.108).abs() < 0.0005,
        "{}",
        land.non_measured_share()
    );
    assert_eq!(
        land.metadata.instrument.manufacturer.as_deref(),
        Some("Sensofar")
    );
    assert_eq!(land.metadata.instrument.model.as_deref(), Some("Sneox1"));
    assert_eq!(land.metadata.date.as_deref(), Some("2018-09-15T17:46:09"));
    agrees_with_oracle(&instruments().join("sample-land.x3p"), &land, 0.0);
    // Its main.xml was edited after its checksum was written: a warning, not a refusal.
    let logo = read("csafe-logo.x3p");
    assert_eq!(logo.size(), (741, 419));
    // Non-square by a hair, as written: 6.45000000000095e-07 × 6.45e-07 m.
    assert_eq!((logo.dx_m, logo.dy_m), (6.45000000000095e-07, 6.45e-07));
    assert!(
        logo.warnings
            .iter()
            .any(|w| w.contains("main.xml was edited")),
        "{:?}",
        logo.warnings
    );
    agrees_with_oracle(&instruments().join("csafe-logo.x3p"), &logo, 0.0);
    let pyramid = read("pyramid.x3p");
    assert_eq!(pyramid.size(), (5, 5));
    assert_eq!(*pyramid.heights_m.get(2, 2), 10.0, "the float32 apex");
    agrees_with_oracle(&instruments().join("pyramid.x3p"), &pyramid, 0.0);
}

#[test]
#[ignore = "needs ../shared (data/instruments) and python3 with numpy and surfalize"]
fn opd_sur_plu_and_sdf_read_as_their_upstream_tests_assert() {
    // SurfaceTopography's test_opd: 640 × 480, 0.125909140 × 0.094431855 mm, height scale
    // factor 0.0005772949829101563 (mm per raw unit; the oracle applies it).
    let opd = read("opd-1.opd");
    assert_eq!(opd.size(), (640, 480));
    assert!(close(640.0 * opd.dx_m * 1e3, 0.125909140, 1e-6));
    assert!(close(480.0 * opd.dy_m * 1e3, 0.094431855, 1e-6));
    assert_eq!(opd.non_measured(), 116);
    assert_eq!(opd.metadata.date.as_deref(), Some("2015-07-07T16:19:48"));
    agrees_with_oracle(&instruments().join("opd-1.opd"), &opd, 1e-6);

    // SurfaceTopography's test_sur: 512 × 512, 0.151319552 (file unit m), 233009 points
    // marked non-measured, RMS height over the measured points 0.0011131994265859693 m.
    let sur = read("sur-3.sur");
    assert_eq!(sur.size(), (512, 512));
    assert!(
        close(512.0 * sur.dx_m, 0.151319552, 1e-6) && close(512.0 * sur.dy_m, 0.151319552, 1e-6)
    );
    assert_eq!(sur.non_measured(), 233009);
    assert!(
        close(sur.rms_m(), 0.0011131994265859693, 1e-6),
        "{}",
        sur.rms_m()
    );
    agrees_with_oracle(&instruments().join("sur-3.sur"), &sur, 1e-9);

    // surfalize's test file: 768 × 576 at 0.332 µm (f32).
    let plu = read("surfalize-test_1.plu");
    assert_eq!(plu.size(), (768, 576));
    assert!(close(plu.dx_m, 0.332e-6, 1e-6) && close(plu.dy_m, 0.332e-6, 1e-6));
    assert_eq!(plu.metadata.date.as_deref(), Some("2021-04-19T11:40:13"));
    agrees_with_oracle(&instruments().join("surfalize-test_1.plu"), &plu, 1e-12);

    // SurfaceTopography's test_sdf: 7 × 4 points, 7.0 × 4.0 µm, heights in µm.
    let sdf = read("sdf-1.sdf");
    assert_eq!(sdf.size(), (7, 4));
    assert_eq!((7.0 * sdf.dx_m, 4.0 * sdf.dy_m), (7e-6, 4e-6));
    assert_eq!(*sdf.heights_m.get(0, 0), 1e-6);
    assert_eq!(sdf.metadata.creator.as_deref(), Some("Tom Jones"));
    assert_eq!(
        sdf.metadata.instrument.manufacturer.as_deref(),
        Some("ISOTC213")
    );
    agrees_with_oracle(&instruments().join("sdf-1.sdf"), &sdf, 1e-12);

    for (name, format) in [
        ("sample-land.x3p", InstrumentFormat::X3p),
        ("opd-1.opd", InstrumentFormat::Opd),
        ("sur-3.sur", InstrumentFormat::Sur),
        ("surfalize-test_1.plu", InstrumentFormat::Plu),
        ("sdf-1.sdf", InstrumentFormat::Sdf),
    ] {
        assert_eq!(
            InstrumentFormat::sniff(&instruments().join(name)),
            Some(format),
            "{name}"
        );
    }
}

#[test]
#[ignore = "needs ../shared (data/instruments) and python3 with numpy and surfalize"]
fn x3p_and_sdf_written_read_back_bit_for_bit_and_surfalize_reads_the_x3p() {
    let dir = tempfile::tempdir().unwrap();
    for name in [
        "sample-land.x3p",
        "csafe-logo.x3p",
        "pyramid.x3p",
        "opd-1.opd",
        "sur-3.sur",
        "sdf-1.sdf",
    ] {
        let original = read(name);
        let written = dir.path().join(format!("{name}.x3p"));
        x3p::write(&written, &original).unwrap();
        let back = formats::read_topography(&written, &ReadLimits::default()).unwrap();
        same_bits(&back, &original);
        assert_eq!(
            back.metadata.instrument, original.metadata.instrument,
            "{name}"
        );
        assert_eq!(back.metadata.date, original.metadata.date, "{name}");
        assert!(back.warnings.is_empty(), "{name}: {:?}", back.warnings);
        // The oracle reads the written archive (and checks the MD5 of its data).
        agrees_with_oracle(&written, &original, 0.0);
        for encoding in [sdf::Encoding::Binary, sdf::Encoding::Ascii] {
            let path = dir.path().join(format!("{name}-{encoding:?}.sdf"));
            sdf::write(&path, &original, encoding).unwrap();
            same_bits(
                &formats::read_topography(&path, &ReadLimits::default()).unwrap(),
                &original,
            );
        }
    }
    // surfalize, an independent X3P reader, reads what the library wrote: grid, spacing and
    // every height (µm in surfalize), the non-measured points NaN.
    let land = read("sample-land.x3p");
    let written = dir.path().join("land.x3p");
    x3p::write(&written, &land).unwrap();
    let out = dir.path().join("surfalize.f64");
    let script = "import sys, json, numpy as np\nfrom surfalize import Surface\ns = Surface.load(sys.argv[1])\nnp.ascontiguousarray(s.data, '<f8').tofile(sys.argv[2])\nprint(json.dumps({'shape': list(s.data.shape), 'dx': s.step_x, 'dy': s.step_y}))";
    let run = Command::new("python3")
        .args(["-c", script])
        .arg(&written)
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let info: Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(info["shape"], serde_json::json!([256, 918]));
    assert!(
        close(info["dx"].as_f64().unwrap(), 2.58, 1e-12)
            && close(info["dy"].as_f64().unwrap(), 2.58, 1e-12)
    );
    let theirs: Vec<f64> = std::fs::read(&out)
        .unwrap()
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    for (a, b) in land.heights_m.as_slice().iter().zip(&theirs) {
        assert!(
            (a.is_nan() && b.is_nan()) || close(a * 1e6, *b, 1e-12),
            "{a} m vs surfalize {b} µm"
        );
    }
}

/// `t` with every `step.0`-th column and `step.1`-th row: the spacings grow by the steps, so
/// a real file becomes one of non-square pixels.
fn thinned(t: &Topography, step: (usize, usize)) -> Topography {
    let (w, h) = t.size();
    let (nw, nh) = (w.div_ceil(step.0), h.div_ceil(step.1));
    Topography {
        heights_m: microtexture::Grid::from_fn(nw, nh, |c, r| {
            *t.heights_m.get(c * step.0, r * step.1)
        }),
        dx_m: t.dx_m * step.0 as f64,
        dy_m: t.dy_m * step.1 as f64,
        ..t.clone()
    }
}

/// surfalize's parameters (`tests/oracles/iso_parameters.py`) of `field` and of its
/// form-removed, filled surface, as that script's JSON.
fn surfalize_parameters(field: &HeightField) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (field.width(), field.height());
    let raw: Vec<f64> = field
        .heights_mm
        .as_slice()
        .iter()
        .map(|&v| v as f64 * 1e3)
        .collect();
    let mut filled = remove_form(field, Form::Plane).unwrap();
    laplace_fill(&mut filled, (w, h), field.spacing_mm()).unwrap();
    let bytes = |v: &[f64]| -> Vec<u8> { v.iter().flat_map(|x| x.to_le_bytes()).collect() };
    let (raw_path, filled_path) = (dir.path().join("raw.f64"), dir.path().join("filled.f64"));
    std::fs::write(&raw_path, bytes(&raw)).unwrap();
    let filled_um: Vec<f64> = filled.iter().map(|v| v * 1e3).collect();
    std::fs::write(&filled_path, bytes(&filled_um)).unwrap();
    let run = Command::new("python3")
        .arg(workspace().join("tests/oracles/iso_parameters.py"))
        .args([&raw_path, &filled_path])
        .args([
            w.to_string(),
            h.to_string(),
            (field.pixel_size_mm * 1e3).to_string(),
            (field.pixel_size_y_mm * 1e3).to_string(),
        ])
        .output()
        .expect("python3");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    serde_json::from_slice(&run.stdout).unwrap()
}

#[test]
#[ignore = "needs ../shared (data/instruments) and python3 with numpy and surfalize"]
fn the_iso_parameters_of_instrument_files_agree_with_surfalize_within_one_percent() {
    // Height parameters over the measured points (surfalize: non-measured points masked, so
    // left out of its levelling and its statistics); Sdq, Sdr and Sal of the surface the
    // analysis fills (Laplace interpolation after the plane), which surfalize is given, since
    // it computes nothing on a surface with non-measured points until they are filled.
    let dir = tempfile::tempdir().unwrap();
    let land = read("sample-land.x3p");
    let plu = read("surfalize-test_1.plu");
    // Non-square pixels from real files: the land's rows 3 apart (2.58 × 7.74 µm, with its
    // non-measured points), the PLU's columns 2 apart (0.664 × 0.332 µm), written as X3P and
    // read back as a user's file would be.
    let mut cases: Vec<(String, Topography)> = [
        "sample-land.x3p",
        "csafe-logo.x3p",
        "opd-1.opd",
        "sur-3.sur",
        "surfalize-test_1.plu",
    ]
    .iter()
    .map(|name| (name.to_string(), read(name)))
    .collect();
    for (name, t) in [
        ("sample-land rows ×3", thinned(&land, (1, 3))),
        ("plu columns ×2", thinned(&plu, (2, 1))),
    ] {
        let path = dir.path().join(format!("{name}.x3p"));
        x3p::write(&path, &t).unwrap();
        cases.push((
            name.into(),
            formats::read_topography(&path, &ReadLimits::default()).unwrap(),
        ));
    }
    let mut failures = Vec::new();
    for (name, topography) in &cases {
        let field = height_field(Path::new(name), topography).unwrap();
        let ours = analyze_height(&field, &AnalysisOptions::default()).unwrap();
        assert_eq!(
            ours.non_measured.points,
            topography.non_measured(),
            "{name}"
        );
        assert_eq!(
            (ours.pixel_size_mm, ours.pixel_size_y_mm),
            field.spacing_mm()
        );
        let theirs = surfalize_parameters(&field);
        let p = &ours.parameters;
        let sal_um = p.spatial.sal_mm.unwrap() * 1e3;
        let pairs = [
            ("Sa", p.height.sa_um, &theirs["height"]["Sa"]),
            ("Sq", p.height.sq_um, &theirs["height"]["Sq"]),
            ("Sz", p.height.sz_um, &theirs["height"]["Sz"]),
            ("Ssk", p.height.ssk, &theirs["height"]["Ssk"]),
            ("Sku", p.height.sku, &theirs["height"]["Sku"]),
            ("Sdq", p.hybrid.sdq, &theirs["areal"]["Sdq"]),
            ("Sdr", p.hybrid.sdr_percent, &theirs["areal"]["Sdr"]),
            ("Sal", sal_um, &theirs["areal"]["Sal"]),
        ];
        for (parameter, ours, theirs) in pairs {
            let theirs = theirs.as_f64().unwrap();
            let relative = (ours - theirs).abs() / theirs.abs();
            eprintln!(
                "{name:>22} {parameter:>3}: ours {ours:.6e}, surfalize {theirs:.6e} ({:+.4} %)",
                100.0 * (ours - theirs) / theirs.abs()
            );
            // A flat field's Sdr is the rounding of `area / projected − 1` (≈ 1e-13 % for the
            // CSAFE logo, Sdq 6e-8): compared absolutely there.
            let rounding = parameter == "Sdr" && (ours - theirs).abs() < 1e-9;
            if relative > 0.01 && !rounding {
                failures.push(format!("{name} {parameter}: {ours} vs {theirs}"));
            }
        }
        for (method, own) in theirs["own_fill"].as_object().into_iter().flatten() {
            eprintln!(
                "{name:>22} surfalize filling by {method}: Sdq {:.4}, Sdr {:.4} %, Sal {:.4} µm (ours {:.4}, {:.4} %, {sal_um:.4} µm)",
                own["Sdq"].as_f64().unwrap(),
                own["Sdr"].as_f64().unwrap(),
                own["Sal"].as_f64().unwrap(),
                p.hybrid.sdq,
                p.hybrid.sdr_percent,
            );
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
