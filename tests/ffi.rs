//! The C ABI seen from C: the programs in `tests/c/` are compiled with the system C compiler
//! (`$CC`, default `cc`) against `include/microtexture.h` only, linked to the `libmicrotexture`
//! that Cargo built for this test, and run; their output is checked against the Rust API.
//!
//! The memory check is a test of its own, ignored by default with its reason ("needs
//! valgrind"): it runs every program of the other tests under valgrind's memcheck (full leak
//! check; any error or definite/indirect/possible leak fails it; `tests/c/valgrind.supp` names
//! the process-lifetime caches that are not leaks), and fails without valgrind instead of
//! passing. The other tests run the programs directly and check what they print, so that each
//! program runs under memcheck once per `--include-ignored` run; `MT_VALGRIND=1` runs them
//! under memcheck too (valgrind required).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use microtexture_core::capture::{Capture, Samples};
use microtexture_core::color::Encoding;
use microtexture_core::lights::Ring;
use microtexture_core::mesh::{Mesh, MeshOptions};
use microtexture_core::pipeline::{reconstruct, ReconstructOptions, Reconstruction};
use microtexture_core::progress::NoProgress;
use microtexture_e2e::{copy_twill_sample, twill_sample, workspace};

/// Builds `libmicrotexture` with this test binary's profile and target folder, once, and
/// returns the folder holding it (`target/<profile>`). Cargo does not build a cdylib-only
/// library for a test target, so the harness asks it to; after `cargo build` or a previous run
/// this is a no-op.
fn library_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let exe = std::env::current_exe().expect("test binary path");
        let profile_dir = exe
            .parent()
            .and_then(Path::parent)
            .expect("test binaries live in target/<profile>/deps");
        let target_dir = profile_dir.parent().expect("target folder");
        let profile = profile_dir.file_name().unwrap().to_str().unwrap();
        let profile = if profile == "debug" { "dev" } else { profile };
        let status = Command::new(env!("CARGO"))
            .args([
                "build",
                "--quiet",
                "-p",
                "microtexture-ffi",
                "--lib",
                "--profile",
                profile,
            ])
            .arg("--target-dir")
            .arg(target_dir)
            .status()
            .expect("run cargo");
        assert!(status.success(), "cargo build -p microtexture-ffi failed");
        assert!(profile_dir.join("libmicrotexture.so").is_file());
        // The library names itself by its SONAME, as an installed one is found; the link is what
        // an installation (or a package) provides beside it.
        let soname = profile_dir.join(soname());
        if std::fs::symlink_metadata(&soname).is_err() {
            std::os::unix::fs::symlink("libmicrotexture.so", &soname).unwrap();
        }
        profile_dir.to_owned()
    })
}

/// The ELF SONAME the library carries (`ffi/build.rs`): the workspace's major version, or
/// `0.<minor>` before 1.0.
fn soname() -> String {
    match env!("CARGO_PKG_VERSION_MAJOR") {
        "0" => format!("libmicrotexture.so.0.{}", env!("CARGO_PKG_VERSION_MINOR")),
        major => format!("libmicrotexture.so.{major}"),
    }
}

#[test]
fn the_shared_library_carries_its_soname() {
    let dynamic = Command::new("readelf")
        .arg("-d")
        .arg(library_dir().join("libmicrotexture.so"))
        .output()
        .expect("readelf (binutils)");
    let text = String::from_utf8_lossy(&dynamic.stdout);
    assert!(
        text.contains(&format!("Library soname: [{}]", soname())),
        "{text}"
    );
}

/// Compiles `tests/c/<name>.c` with warnings as errors into `dir`.
fn compile(name: &str, dir: &Path) -> PathBuf {
    let compiler = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let root = workspace();
    let library = library_dir();
    let exe = dir.join(name);
    let output = Command::new(&compiler)
        .args([
            "-std=c11",
            "-O1",
            "-g",
            "-Wall",
            "-Wextra",
            "-Wpedantic",
            "-Werror",
        ])
        .arg("-I")
        .arg(root.join("include"))
        .arg(root.join("tests/c").join(format!("{name}.c")))
        .arg("-o")
        .arg(&exe)
        .arg(format!("-L{}", library.display()))
        .arg(format!("-Wl,-rpath,{}", library.display()))
        .args(["-lmicrotexture", "-lpthread"])
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{compiler}`: {e}"));
    assert!(
        output.status.success(),
        "{name}.c does not compile:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    exe
}

/// Whether `MT_VALGRIND=1` asks for every program under memcheck.
fn use_valgrind() -> bool {
    std::env::var("MT_VALGRIND").is_ok_and(|v| v == "1")
}

thread_local! {
    /// Set by [`the_c_programs_run_clean_under_memcheck`]: this thread's programs must run
    /// under memcheck.
    static MEMCHECK_REQUIRED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Whether this thread's programs run under memcheck (then valgrind must be on the PATH).
fn memcheck() -> bool {
    if !(MEMCHECK_REQUIRED.get() || use_valgrind()) {
        return false;
    }
    let found = Command::new("valgrind")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        found,
        "valgrind is not on the PATH: the memory check cannot run"
    );
    true
}

#[test]
#[ignore = "needs valgrind (every C program of the other tests, under memcheck)"]
fn the_c_programs_run_clean_under_memcheck() {
    MEMCHECK_REQUIRED.set(true);
    c_reconstruction_of_the_sample_is_the_rust_apis();
    c_analysis_of_the_sample_is_the_rust_apis_bit_for_bit();
    c_misuse_gets_the_right_status_and_message();
    c_two_ring_device_from_memory_reconstructs_as_its_folder_and_profile();
    c_concurrent_calls_on_one_capture_agree();
    c_scan_of_simulated_devices_reconstructs_and_every_fault_is_reported();
    c_scans_with_the_shipped_profiles_reconstruct_within_half_a_degree();
    c_calibrations_write_what_the_rust_api_writes_and_find_the_rendered_device();
    c_remixes_are_the_rust_apis_and_every_misuse_is_named();
    c_displacement_is_the_rust_apis_keeps_a_box_closed_and_names_every_misuse();
    c_printable_solids_are_the_rust_apis_and_their_files_are_what_the_cli_writes();
    c_library_records_and_searches_are_the_rust_apis_and_every_misuse_is_named();
    c_an_instrument_file_with_non_square_pixels_opens_with_both_spacings();
    c_reflectance_maps_are_the_rust_apis_and_only_a_fitted_texture_has_them();
    the_readme_c_example_prints_the_rust_apis_numbers();
}

/// Exit code valgrind returns when it finds an error or leak.
const VALGRIND_ERROR_EXIT: i32 = 97;

/// Runs `exe` with `args` (under memcheck where available) and returns its standard output;
/// fails on a non-zero exit.
fn run(exe: &Path, args: &[&Path]) -> String {
    run_checked(exe, args, memcheck())
}

/// [`run`], under memcheck only if `memcheck`.
fn run_checked(exe: &Path, args: &[&Path], memcheck: bool) -> String {
    let mut command = if memcheck {
        let mut command = Command::new("valgrind");
        command
            .args([
                "--tool=memcheck",
                "--quiet",
                "--leak-check=full",
                "--show-leak-kinds=definite,indirect,possible",
                "--errors-for-leak-kinds=definite,indirect,possible",
            ])
            .arg(format!("--error-exitcode={VALGRIND_ERROR_EXIT}"))
            .arg(format!(
                "--suppressions={}",
                workspace().join("tests/c/valgrind.supp").display()
            ))
            .arg(exe);
        command
    } else {
        Command::new(exe)
    };
    let output = command.args(args).output().expect("run the C test");
    let stdout = String::from_utf8_lossy(&output.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "{} failed ({}):\n{stdout}\n{stderr}",
        exe.display(),
        output.status
    );
    stdout
}

/// The whitespace-separated fields after `key` on the output line starting with `key`.
fn fields<'a>(output: &'a str, key: &str) -> Vec<&'a str> {
    let line = output
        .lines()
        .find(|l| l.starts_with(&format!("{key} ")))
        .unwrap_or_else(|| panic!("no `{key}` line in:\n{output}"));
    line.split_whitespace().skip(1).collect()
}

/// The number after `name` in `fields`.
fn number(fields: &[&str], name: &str) -> f64 {
    let at = fields
        .iter()
        .position(|f| *f == name)
        .unwrap_or_else(|| panic!("no `{name}` in {fields:?}"));
    fields[at + 1].parse().expect("a number")
}

fn read_floats(path: &Path) -> Vec<f32> {
    std::fs::read(path)
        .expect("raw floats from the C test")
        .chunks_exact(4)
        .map(|b| f32::from_ne_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

/// Asserts two float arrays are equal bit for bit.
fn assert_identical(c: &[f32], rust: &[f32], what: &str) {
    assert_eq!(c.len(), rust.len(), "{what}: lengths");
    let differing = c
        .iter()
        .zip(rust)
        .filter(|(a, b)| a.to_bits() != b.to_bits())
        .count();
    assert_eq!(
        differing, 0,
        "{what}: {differing} values differ from the Rust API's"
    );
}

/// Asserts that the height and normals a C test wrote (`read(map)`) are `expected`'s, bit for
/// bit.
fn assert_height_and_normals(
    read: impl Fn(&str) -> Vec<f32>,
    expected: &Reconstruction,
    tag: &str,
) {
    assert_identical(
        &read("height"),
        expected.texture.height_field().heights_mm.as_slice(),
        tag,
    );
    let normals = expected.texture.normals().as_slice().as_flattened();
    assert_identical(&read("normals"), normals, tag);
}

/// Writes the sample's decoded images as raw bytes for the memory-capture path.
fn write_raw_images(capture: &Capture, ring: &Ring, dir: &Path) {
    let frame = &capture.frames()[0];
    std::fs::write(
        dir.join("desc.txt"),
        format!(
            "{} {} {} {} {} {} {} {}\n",
            frame.width,
            frame.height,
            frame.channels,
            ring.count,
            ring.radius_mm,
            ring.height_mm,
            ring.first_azimuth_deg,
            capture.manifest().pixel_size_mm
        ),
    )
    .unwrap();
    for (k, frame) in capture.frames().iter().enumerate() {
        let Samples::U8(samples) = &frame.samples else {
            panic!("the twill sample is 8-bit")
        };
        std::fs::write(dir.join(format!("led_{k}.raw")), samples).unwrap();
    }
}

fn rust_reconstruction(capture: &Capture) -> Reconstruction {
    reconstruct(capture, &ReconstructOptions::default(), &mut NoProgress).expect("reconstruct")
}

#[test]
fn c_reconstruction_of_the_sample_is_the_rust_apis() {
    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("reconstruct", scratch.path());
    let capture = Capture::open(&twill_sample()).expect("sample");
    let microtexture_core::lights::LightModel::Ring(ring) = &capture.manifest().lights else {
        panic!("the twill sample uses the ring")
    };
    let raw = scratch.path().join("raw");
    std::fs::create_dir(&raw).unwrap();
    write_raw_images(&capture, ring, &raw);
    // A device profile describing the sample's images: its capture.json under the profile format.
    let profile = scratch.path().join("profile.json");
    std::fs::write(&profile, capture.manifest().to_profile_json()).unwrap();
    let out = scratch.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let output = run(&exe, &[&twill_sample(), &profile, &raw, &out]);
    let expected = rust_reconstruction(&capture);
    let (w, h) = (capture.width(), capture.height());
    let mut as_linear = capture.clone();
    as_linear.set_encoding(Encoding::Linear);
    let linear = rust_reconstruction(&as_linear);
    let robust_options = ReconstructOptions {
        solver: microtexture_core::solve::Solver::named("robust").unwrap(),
        integration: microtexture_core::integrate::Integration::WeightedPoisson,
        ..ReconstructOptions::default()
    };
    let robust = reconstruct(&capture, &robust_options, &mut NoProgress).expect("robust");
    let levelled_options = ReconstructOptions {
        form: microtexture_core::analysis::filter::Form::Polynomial(2),
        l_filter_mm: Some(2.0),
        ..ReconstructOptions::default()
    };
    let levelled = reconstruct(&capture, &levelled_options, &mut NoProgress).expect("levelled");

    // Folder, profile and memory capture all give exactly the Rust API's maps, and the
    // encoding override exactly the Rust API's with that encoding.
    for (tag, expected) in [
        ("folder", &expected),
        ("profile", &expected),
        ("memory", &expected),
        ("linear", &linear),
        ("robust", &robust),
        ("levelled", &levelled),
    ] {
        let read = |map: &str| read_floats(&out.join(format!("{tag}_{map}.f32")));
        assert_height_and_normals(read, expected, tag);
        let albedo = expected.texture.albedo().as_slice().as_flattened();
        assert_identical(&read("albedo"), albedo, tag);
        let size = fields(&output, tag);
        assert_eq!((size[1], size[2]), (&*w.to_string(), &*h.to_string()));
        let (min, max) = expected.texture.height_field().range_mm();
        assert_eq!(number(&size, "height_mm") as f32, min);
        assert_eq!(size[size.len() - 1].parse::<f32>().unwrap(), max);
    }
    // The override took effect: linear decoding of sRGB samples changes the heights.
    assert_ne!(
        linear.texture.height_field().heights_mm,
        expected.texture.height_field().heights_mm
    );
    assert_eq!(fields(&output, "version"), [env!("CARGO_PKG_VERSION")]);
    assert_eq!(
        number(&fields(&output, "capture"), "images") as usize,
        capture.frames().len()
    );
    // Progress before each stage: solve, integrate, done.
    let stages: Vec<&str> = output
        .lines()
        .filter_map(|l| l.strip_prefix("progress "))
        .collect();
    assert_eq!(stages, ["0.00 solve", "0.50 integrate", "1.00 done"]);
    assert_eq!(fields(&output, "progress_calls"), ["3"]);

    check_meshes(&output, &expected);
    check_statistics(&output, &expected);

    // The written height.tiff holds the same heights.
    let written =
        microtexture_core::formats::maps::read_tiff_grid(&out.join("outputs/height.tiff"))
            .expect("height.tiff written through the C API");
    assert_identical(
        written.as_slice(),
        expected.texture.height_field().heights_mm.as_slice(),
        "height.tiff",
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("outputs/report.json")).unwrap())
            .unwrap();
    assert_eq!(report["mesh"]["step"], 2);
    // Every mesh by default; with the three mesh flags 0 the maps only, as report.json says.
    let listing = |dir: &Path| -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    let with_meshes = listing(&out.join("outputs"));
    for mesh in ["mesh.obj", "mesh.mtl", "mesh.ply", "mesh.stl"] {
        assert!(with_meshes.contains(&mesh.to_owned()), "{with_meshes:?}");
    }
    let maps_only = listing(&out.join("maps_only"));
    assert!(
        maps_only.iter().all(|name| !name.starts_with("mesh.")),
        "{maps_only:?}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("maps_only/report.json")).unwrap())
            .unwrap();
    assert!(report["mesh"].is_null());
    let mut listed: Vec<String> = report["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap().to_owned())
        .collect();
    listed.sort();
    assert_eq!(listed, maps_only);
    let selected = listing(&out.join("selected"));
    assert_eq!(
        selected,
        [
            "height.tiff",
            "mesh.mtl",
            "mesh.obj",
            "mesh.stl",
            "report.json"
        ]
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("selected/report.json")).unwrap())
            .unwrap();
    assert!(report["analysis"].is_null(), "{}", report["analysis"]);
}

/// Mesh counts and extents against the grid's geometry (x = (col + 0.5 − W/2)·Δ, …).
fn check_meshes(output: &str, expected: &Reconstruction) {
    let height = &expected.texture.height_field();
    let (w, h, pixel_mm) = (height.width(), height.height(), height.pixel_size_mm);
    let (min_mm, max_mm) = height.range_mm();
    let lines: Vec<Vec<&str>> = output
        .lines()
        .filter(|l| l.starts_with("mesh "))
        .map(|l| l.split_whitespace().skip(1).collect())
        .collect();
    assert_eq!(lines.len(), 2);
    let sheet = &lines[0];
    assert_eq!(number(sheet, "vertices") as usize, w * h);
    assert_eq!(number(sheet, "triangles") as usize, 2 * (w - 1) * (h - 1));
    assert_eq!(number(sheet, "max_index") as usize, w * h - 1);
    let at = |fields: &[&str], name: &str, i: usize| -> f64 {
        let p = fields.iter().position(|f| *f == name).unwrap();
        fields[p + 1 + i].parse().unwrap()
    };
    let half_x = (w as f64 / 2.0 - 0.5) * pixel_mm;
    let half_y = (h as f64 / 2.0 - 0.5) * pixel_mm;
    for (i, half) in [half_x, half_y].into_iter().enumerate() {
        assert!((at(sheet, "min_mm", i) + half).abs() < 1e-6);
        assert!((at(sheet, "max_mm", i) - half).abs() < 1e-6);
    }
    assert_eq!(at(sheet, "min_mm", 2) as f32, min_mm);
    assert_eq!(at(sheet, "max_mm", 2) as f32, max_mm);
    // Texel-centre UVs: (col + ½)/W, v up.
    let uv = |i| at(sheet, "uv", i);
    assert!((uv(0) - 0.5 / w as f64).abs() < 1e-6 && (uv(1) - 0.5 / h as f64).abs() < 1e-6);
    assert!((uv(2) - (1.0 - 0.5 / w as f64)).abs() < 1e-6);
    assert!(
        number(sheet, "mean_color") > 10.0,
        "vertex colours from the albedo"
    );

    // Step 4 with a 0.5 mm base: the Rust API's own mesh, and a bottom 0.5 mm below.
    let solid = &lines[1];
    let options = MeshOptions {
        step: 4,
        base_thickness_mm: Some(0.5),
        ..MeshOptions::default()
    };
    let mesh = Mesh::from_height_field(height, Some(expected.texture.albedo()), &options).unwrap();
    assert_eq!(number(solid, "vertices") as usize, mesh.positions_mm.len());
    assert_eq!(number(solid, "triangles") as usize, mesh.triangles.len());
    for axis in 0..3 {
        let coordinate = mesh.positions_mm.iter().map(|p| p[axis]);
        let lowest = coordinate.clone().fold(f32::INFINITY, f32::min);
        let highest = coordinate.fold(f32::NEG_INFINITY, f32::max);
        assert_eq!(at(solid, "min_mm", axis) as f32, lowest);
        assert_eq!(at(solid, "max_mm", axis) as f32, highest);
    }
    // The solid's bottom lies 0.5 mm below its lowest sampled surface vertex.
    let surface_vertices = (w - 1).div_ceil(4) + 1;
    let surface_vertices = surface_vertices * ((h - 1).div_ceil(4) + 1);
    let lowest_surface = mesh.positions_mm[..surface_vertices]
        .iter()
        .map(|p| p[2])
        .fold(f32::INFINITY, f32::min);
    assert!((at(solid, "min_mm", 2) - (lowest_surface as f64 - 0.5)).abs() < 1e-6);
}

fn check_statistics(output: &str, expected: &Reconstruction) {
    let height = microtexture_core::texture::statistics::height_statistics(
        expected.texture.height_field().heights_mm.as_slice(),
    );
    let albedo = microtexture_core::texture::statistics::albedo_grey_statistics(
        expected.texture.albedo().as_slice(),
    );
    for (name, stats) in [("height", height), ("albedo_grey", albedo)] {
        let line = fields(output, &format!("stats {name}"));
        assert_eq!(number(&line, "mean"), stats.mean, "{name}");
        assert_eq!(number(&line, "std_dev"), stats.std_dev, "{name}");
        assert_eq!(number(&line, "skewness"), stats.skewness, "{name}");
        assert_eq!(number(&line, "entropy_bits"), stats.entropy_bits, "{name}");
        assert_eq!(number(&line, "range"), stats.histogram_range.0, "{name}");
        assert_eq!(
            number(&line, "count") as u64,
            stats.histogram.iter().sum::<u64>()
        );
    }
}

#[test]
fn c_analysis_of_the_sample_is_the_rust_apis_bit_for_bit() {
    use microtexture_core::analysis::filter::Form;
    use microtexture_core::analysis::{analyze, AnalysisOptions};
    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("analyze", scratch.path());
    let output = run(&exe, &[&twill_sample(), scratch.path()]);
    let capture = Capture::open(&twill_sample()).expect("sample");
    let texture = rust_reconstruction(&capture).texture;
    for (tag, options) in [
        ("default", AnalysisOptions::default()),
        (
            "poly2_s0.05_l2.5",
            AnalysisOptions {
                form: Form::Polynomial(2),
                s_filter_mm: Some(0.05),
                l_filter_mm: Some(2.5),
                iso_nesting: false,
            },
        ),
        (
            "none_iso",
            AnalysisOptions {
                form: Form::None,
                iso_nesting: true,
                ..AnalysisOptions::default()
            },
        ),
    ] {
        let analysis = analyze(&texture, &options).unwrap();
        // `analysis TAG name value …`: the fields after the tag.
        let line = &fields(&output, &format!("analysis {tag}"))[1..];
        let json = analysis.to_json();
        // Every parameter of analysis.json (null: NaN in C), the spectrum's summary and the
        // filters as applied.
        let (parameters, summary) = (&json["parameters"], &json["spectrum"]["summary"]);
        let mut expected: Vec<(&str, Option<f64>)> = [
            ("sa_um", "Sa_um"),
            ("sq_um", "Sq_um"),
            ("ssk", "Ssk"),
            ("sku", "Sku"),
            ("sp_um", "Sp_um"),
            ("sv_um", "Sv_um"),
            ("sz_um", "Sz_um"),
            ("sdq", "Sdq"),
            ("sdr_percent", "Sdr_percent"),
            ("sal_mm", "Sal_mm"),
            ("str", "Str"),
            ("std_deg", "Std_deg"),
            ("sk_um", "Sk_um"),
            ("spk_um", "Spk_um"),
            ("svk_um", "Svk_um"),
            ("smr1_percent", "Smr1_percent"),
            ("smr2_percent", "Smr2_percent"),
            ("vmp_ml_m2", "Vmp_ml_m2"),
            ("vmc_ml_m2", "Vmc_ml_m2"),
            ("vvc_ml_m2", "Vvc_ml_m2"),
            ("vvv_ml_m2", "Vvv_ml_m2"),
            ("spd_per_mm2", "Spd_per_mm2"),
            ("spc_per_mm", "Spc_per_mm"),
        ]
        .into_iter()
        .map(|(c, json_name)| (c, parameters[json_name].as_f64()))
        .collect();
        for name in [
            "dominant_period_mm",
            "dominant_direction_deg",
            "lay_direction_deg",
            "psd_slope",
            "hurst_exponent",
        ] {
            expected.push((name, summary[name].as_f64()));
        }
        expected.push((
            "s_filter_mm",
            Some(analysis.filters.s_filter_mm.unwrap_or(0.0)),
        ));
        expected.push((
            "l_filter_mm",
            Some(analysis.filters.l_filter_mm.unwrap_or(0.0)),
        ));
        assert_eq!(
            line.len(),
            2 * expected.len(),
            "{tag}: every field printed once"
        );
        for (name, value) in expected {
            let c: f64 = line[line.iter().position(|f| *f == name).unwrap() + 1]
                .parse()
                .unwrap();
            match value {
                Some(v) => assert_eq!(c.to_bits(), v.to_bits(), "{tag} {name}: C {c}, Rust {v}"),
                None => assert!(c.is_nan(), "{tag} {name}: C {c}, undefined in Rust"),
            }
        }
    }
    // The options took effect: the filters as applied, ISO nesting's choice for 0.015 mm pixels.
    assert_eq!(
        number(&fields(&output, "analysis poly2_s0.05_l2.5"), "l_filter_mm"),
        2.5
    );
    assert_eq!(
        number(&fields(&output, "analysis none_iso"), "s_filter_mm"),
        0.05
    );
    // mt_write_analysis wrote what `microtexture analyze` writes, at the stated speed.
    let written = scratch.path().join("analysis");
    for file in [
        "analysis.json",
        "haptic.json",
        "histograms.png",
        "psd.png",
        "haptic.png",
    ] {
        assert!(written.join(file).is_file(), "{file}");
    }
    let haptic: serde_json::Value =
        serde_json::from_slice(&std::fs::read(written.join("haptic.json")).unwrap()).unwrap();
    assert_eq!(haptic["sliding"]["speed_mm_s"], 50.0);
}

#[test]
fn c_misuse_gets_the_right_status_and_message() {
    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("misuse", scratch.path());
    // The sample with one image replaced by garbage.
    let corrupt = scratch.path().join("corrupt");
    copy_twill_sample(&corrupt);
    std::fs::write(corrupt.join("led_3.png"), b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let out = scratch.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let unsafe_dir = scratch.path().join("unsafe");
    unsafe_captures(&unsafe_dir);
    let output = run(&exe, &[&twill_sample(), &corrupt, &out, &unsafe_dir]);
    // "misuse: N checks, 0 failures"
    let summary = fields(&output, "misuse:");
    assert_eq!(summary[2], "0", "{output}");
    assert!(summary[0].parse::<usize>().unwrap() >= 60, "{output}");
}

#[test]
fn c_no_option_value_aborts_or_panics_and_budgets_refuse_before_the_work() {
    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("safety", scratch.path());
    let out = scratch.path().join("out");
    std::fs::create_dir(&out).unwrap();
    // 849 calls (every walked field × its values): outside memcheck (the misuse test covers
    // memory errors).
    let output = run_checked(&exe, &[&twill_sample(), &out], false);
    // "safety: N checks, 0 failures", after "walked N calls".
    let summary = fields(&output, "safety:");
    assert_eq!(summary[2], "0", "{output}");
    let walked: usize = fields(&output, "walked")[0].parse().unwrap();
    assert!(walked >= 849, "{output}");
}

#[test]
fn c_two_ring_device_from_memory_reconstructs_as_its_folder_and_profile() {
    use microtexture_core::lights::LightModel;
    use microtexture_core::sim::elevations::{HIGH_RING, LOW_RING};
    use microtexture_core::sim::{self, CaptureSpec};
    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("rings", scratch.path());
    // 16 LEDs on the two rings of the two-ring scanner, 8-bit sRGB, small enough for memcheck.
    let capture_dir = scratch.path().join("capture");
    let rings = [HIGH_RING, LOW_RING];
    let spec = CaptureSpec {
        width: 160,
        height: 120,
        lights: LightModel::Rings(rings.to_vec()),
        ..CaptureSpec::default()
    };
    sim::write_capture(&spec, &capture_dir, false).unwrap();
    let capture = Capture::open(&capture_dir).unwrap();
    let profile = scratch.path().join("profile.json");
    std::fs::write(&profile, capture.manifest().to_profile_json()).unwrap();
    let raw = scratch.path().join("raw");
    std::fs::create_dir(&raw).unwrap();
    let frame = &capture.frames()[0];
    let mut desc = format!(
        "{} {} {} {} {}\n",
        frame.width,
        frame.height,
        frame.channels,
        spec.pixel_size_mm,
        rings.len()
    );
    for ring in &rings {
        desc += &format!(
            "{} {} {} {}\n",
            ring.count, ring.radius_mm, ring.height_mm, ring.first_azimuth_deg
        );
    }
    std::fs::write(raw.join("desc.txt"), desc).unwrap();
    for (k, frame) in capture.frames().iter().enumerate() {
        let Samples::U8(samples) = &frame.samples else {
            panic!("the rendered capture is 8-bit")
        };
        std::fs::write(raw.join(format!("led_{k}.raw")), samples).unwrap();
    }
    let out = scratch.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let output = run(&exe, &[&capture_dir, &profile, &raw, &out]);
    let expected = rust_reconstruction(&capture);
    for tag in ["folder", "profile", "memory"] {
        let read = |map: &str| read_floats(&out.join(format!("{tag}_{map}.raw")));
        assert_height_and_normals(read, &expected, tag);
    }
    // "rings: N checks, 0 failures"
    let summary = fields(&output, "rings:");
    assert_eq!(summary[2], "0", "{output}");
}

/// The `width × height` unit normals a C test wrote to `path` as raw f32 triples.
fn read_normals(
    path: &Path,
    width: usize,
    height: usize,
) -> microtexture_core::grid::Grid<[f32; 3]> {
    let triples = read_floats(path)
        .chunks_exact(3)
        .map(|n| [n[0], n[1], n[2]])
        .collect();
    microtexture_core::grid::Grid::from_vec(width, height, triples).expect("one normal per pixel")
}

/// Copies of the sample under `dir`: `escape/` names `../led_0.png`, `linked/` has `led_2.png`
/// linked to a file outside it, `fifo/` has a FIFO as `led_5.png`.
fn unsafe_captures(dir: &Path) {
    let copy = |name: &str| -> PathBuf {
        let folder = dir.join(name);
        copy_twill_sample(&folder);
        folder
    };
    let escape = copy("escape");
    let manifest = std::fs::read_to_string(escape.join("capture.json")).unwrap();
    std::fs::write(
        escape.join("capture.json"),
        manifest.replacen("\"led_0.png\"", "\"../led_0.png\"", 1),
    )
    .unwrap();
    let linked = copy("linked");
    std::fs::rename(linked.join("led_2.png"), dir.join("outside.png")).unwrap();
    std::os::unix::fs::symlink(dir.join("outside.png"), linked.join("led_2.png")).unwrap();
    let fifo = copy("fifo");
    std::fs::remove_file(fifo.join("led_5.png")).unwrap();
    assert!(Command::new("mkfifo")
        .arg(fifo.join("led_5.png"))
        .status()
        .unwrap()
        .success());
}

#[test]
fn c_concurrent_calls_on_one_capture_agree() {
    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("threads", scratch.path());
    let output = run(&exe, &[&twill_sample()]);
    assert!(
        output.contains("identical 1, own errors kept 1 1"),
        "{output}"
    );
}

#[test]
fn c_scan_of_simulated_devices_reconstructs_and_every_fault_is_reported() {
    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("scan", scratch.path());
    // The sample's device as a profile, with a dark frame.
    let capture = Capture::open(&twill_sample()).expect("sample");
    let mut profile: serde_json::Value =
        serde_json::from_str(&capture.manifest().to_profile_json()).unwrap();
    profile["dark"] = "dark.png".into();
    let profile_path = scratch.path().join("profile.json");
    std::fs::write(&profile_path, profile.to_string()).unwrap();
    let out = scratch.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let output = run(&exe, &[&profile_path, &out]);
    let summary = fields(&output, "scan-misuse:");
    assert_eq!(summary[2], "0", "{output}");
    let scan = fields(&output, "scan");
    assert_eq!(&scan[..4], ["160", "120", "images", "8"], "{output}");
    // The reconstructed normals against the surface the simulated camera looked at.
    let truth = microtexture_core::sim::sample_surface(
        microtexture_core::sim::Surface::Twill,
        160,
        120,
        capture.manifest().pixel_size_mm,
        0,
    )
    .unwrap();
    let estimate = read_normals(&out.join("normals.f32"), 160, 120);
    let error = microtexture_e2e::mean_angular_error_deg(&estimate, truth.normals(), 2);
    eprintln!("C scan of simulated devices: {error:.3}° mean normal error");
    assert!(error < 1.0, "{error:.3}°");
    // Faults leave no folder behind.
    for n in 1..=8 {
        assert!(
            !out.join(format!("fault_{n}")).exists(),
            "fault_{n} left a folder"
        );
    }
    assert!(out.join("scan/capture.json").is_file());
}

#[test]
fn c_scans_with_the_shipped_profiles_reconstruct_within_half_a_degree() {
    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("scan", scratch.path());
    // The calibrated profile's flat field is fitted to 640×480 images.
    let truth = microtexture_core::sim::sample_surface(
        microtexture_core::sim::Surface::Twill,
        640,
        480,
        0.015,
        0,
    )
    .unwrap();
    for profile in ["ring", "calibrated"] {
        let out = scratch.path().join(profile);
        std::fs::create_dir(&out).unwrap();
        let profile_path = workspace().join(format!("samples/profiles/{profile}.json"));
        // The same calls as the memchecked scan test, at a size too slow for memcheck.
        let output = run_checked(
            &exe,
            &[&profile_path, &out, Path::new("640"), Path::new("480")],
            false,
        );
        assert_eq!(
            &fields(&output, "scan")[..4],
            ["640", "480", "images", "8"],
            "{output}"
        );
        let estimate = read_normals(&out.join("normals.f32"), 640, 480);
        let error = microtexture_e2e::mean_angular_error_deg(&estimate, truth.normals(), 4);
        eprintln!("mt_scan with samples/profiles/{profile}.json: {error:.3}°");
        assert!(error <= 0.5, "{profile}: {error:.3}°");
    }
}

/// Renders the chrome-ball and white-card captures of one device as built (the README's
/// calibration steps on a rendered device, at 320×240 and 0.03 mm/px to stay quick under
/// memcheck, with 6 mm balls): an 8-LED ring with LEDs up to ~0.5 mm off where drawn, ±20 % gains, a cos^1.5
/// lobe, 25 % vignetting. Returns the four ball folders, the white card and a ball under
/// distant lights.
fn calibration_captures(dir: &Path) -> (Vec<PathBuf>, PathBuf, PathBuf) {
    use microtexture_core::sim::{self, CaptureSpec, ChromeBall, LedResponse, RenderOptions};
    let ring = Ring {
        count: 8,
        radius_mm: 10.25,
        height_mm: 20.0,
        first_azimuth_deg: 0.0,
    };
    let device = CaptureSpec {
        width: 320,
        height: 240,
        pixel_size_mm: 0.03,
        lights: sim::jittered_rings(&[ring], 0.3, 7),
        render: RenderOptions {
            noise_sigma: 0.002,
            seed: 7,
            led_response: LedResponse {
                gain_spread: 0.2,
                lobe_exponent: 1.5,
                vignetting: 0.25,
                seed: 7,
            },
            ..RenderOptions::default()
        },
        ..CaptureSpec::default()
    };
    let ball_at = |centre_mm: [f64; 2], diameter_mm: f64| {
        Some(ChromeBall {
            centre_mm,
            diameter_mm,
        })
    };
    // 6 mm balls: at 0.03 mm/px the LEDs' highlights in a 3 mm ball would be a pixel across.
    let balls: Vec<PathBuf> = [[-1.7, 0.5], [1.7, -0.5], [1.7, 0.5], [-1.7, -0.5]]
        .iter()
        .enumerate()
        .map(|(k, &place)| {
            let folder = dir.join(format!("ball_{k}"));
            let spec = CaptureSpec {
                chrome_ball: ball_at(place, 6.0),
                ..device.clone()
            };
            sim::write_capture(&spec, &folder, false).unwrap();
            folder
        })
        .collect();
    let white = dir.join("white");
    let mut spec = CaptureSpec {
        surface: sim::Surface::WhiteCard,
        dark_frame: true,
        ..device.clone()
    };
    spec.render.ambient = 0.02;
    sim::write_capture(&spec, &white, false).unwrap();
    let distant = dir.join("distant");
    let spec = CaptureSpec {
        lights: microtexture_core::lights::LightModel::Distant {
            directions: sim::ring_like_distant_directions(8, 60.0),
        },
        chrome_ball: ball_at([0.0, 0.0], 6.0),
        encoding: Encoding::Linear,
        ..device
    };
    sim::write_capture(&spec, &distant, false).unwrap();
    (balls, white, distant)
}

fn json_file(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn c_calibrations_write_what_the_rust_api_writes_and_find_the_rendered_device() {
    use microtexture_core::calibrate::{
        calibrate_flat_into, calibrate_lights_into, calibrate_ring_into, DeviceDescription,
        ProfileDestination, ProfileOutput,
    };
    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("calibrate", scratch.path());
    let inputs = scratch.path().join("inputs");
    let (balls, white, distant) = calibration_captures(&inputs);
    let c = scratch.path().join("c");
    for folder in ["lights", "ring"] {
        std::fs::create_dir_all(c.join(folder)).unwrap();
    }
    let mut args: Vec<&Path> = vec![&c, &distant];
    args.extend(balls.iter().map(PathBuf::as_path));
    args.push(&white);
    let output = run(&exe, &args);
    let summary = fields(&output, "calibrate:");
    assert_eq!(summary[2], "0", "{output}");

    // The same calibrations through the Rust API (what `microtexture calibrate` runs).
    let rust = scratch.path().join("rust");
    for folder in ["lights", "ring"] {
        std::fs::create_dir_all(rust.join(folder)).unwrap();
    }
    let linear = DeviceDescription {
        pixel_size_mm: 0.03,
        encoding: Encoding::Linear,
        dark: None,
    };
    calibrate_lights_into(
        &distant,
        None,
        Some(&rust.join("lights/calibration.json")),
        Some(ProfileOutput {
            path: &rust.join("lights/profile.json"),
            device: &linear,
        }),
        false,
    )
    .unwrap();
    let ring_device = DeviceDescription {
        pixel_size_mm: 0.03,
        encoding: Encoding::Srgb,
        dark: Some("dark.png".into()),
    };
    let ball_dirs: Vec<&Path> = balls.iter().map(PathBuf::as_path).collect();
    calibrate_ring_into(
        &ball_dirs,
        6.0,
        ProfileOutput {
            path: &rust.join("ring/profile.json"),
            device: &ring_device,
        },
        None,
        false,
    )
    .unwrap();
    calibrate_flat_into(
        &white,
        &rust.join("ring/profile.json"),
        microtexture_core::calibrate::flat_field::DEFAULT_DEGREE,
        ProfileDestination::File(&rust.join("flat.json")),
        false,
    )
    .unwrap();
    for file in [
        "lights/calibration.json",
        "lights/profile.json",
        "ring/profile.json",
        "ring/calibration.json",
        "flat.json",
    ] {
        assert!(
            std::fs::read(c.join(file)).unwrap() == std::fs::read(rust.join(file)).unwrap(),
            "{file} written through the C API differs from the Rust API's"
        );
    }
    // In place: the same profile as into a new file.
    assert_eq!(
        std::fs::read(c.join("inplace.json")).unwrap(),
        std::fs::read(c.join("flat.json")).unwrap()
    );
    // The default calibration.json went into the ball's folder and nothing else anywhere.
    assert!(distant.join("calibration.json").is_file());
    assert_eq!(
        std::fs::read(distant.join("calibration.json")).unwrap(),
        std::fs::read(c.join("lights/calibration.json")).unwrap()
    );
    let mut written: Vec<String> = walk(&c)
        .into_iter()
        .map(|p| p.strip_prefix(&c).unwrap().display().to_string())
        .collect();
    written.sort();
    assert_eq!(
        written,
        [
            "flat.json",
            "inplace.json",
            "lights/calibration.json",
            "lights/profile.json",
            "ring/calibration.json",
            "ring/profile.json"
        ]
    );
    let inputs_now = walk(&inputs);
    assert!(
        inputs_now
            .iter()
            .all(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.')),
        "temporary files left: {inputs_now:?}"
    );

    // Against the rendered device: the LED positions and the distant directions.
    let truth = json_file(&balls[0].join("capture.json"));
    let calibrated = json_file(&c.join("ring/profile.json"));
    let vector = |v: &serde_json::Value, key: &str| -> [f64; 3] {
        let a = v[key].as_array().unwrap();
        [0, 1, 2].map(|i| a[i].as_f64().unwrap())
    };
    let worst_mm = truth["point_lights"]
        .as_array()
        .unwrap()
        .iter()
        .zip(calibrated["point_lights"].as_array().unwrap())
        .map(|(t, c)| {
            let (t, c) = (vector(t, "position_mm"), vector(c, "position_mm"));
            (0..3).map(|i| (t[i] - c[i]).powi(2)).sum::<f64>().sqrt()
        })
        .fold(0.0, f64::max);
    let truth = json_file(&distant.join("capture.json"));
    let calibrated = json_file(&c.join("lights/calibration.json"));
    let worst_deg = truth["lights"]
        .as_array()
        .unwrap()
        .iter()
        .zip(calibrated["lights"].as_array().unwrap())
        .map(|(t, c)| {
            let (t, c) = (vector(t, "direction"), vector(c, "direction"));
            let dot: f64 = (0..3).map(|i| t[i] * c[i]).sum();
            dot.clamp(-1.0, 1.0).acos().to_degrees()
        })
        .fold(0.0, f64::max);
    eprintln!("C calibrations: LED positions worst {worst_mm:.3} mm off, distant lights worst {worst_deg:.3}°");
    assert!(worst_mm <= 0.3, "{worst_mm:.3} mm");
    assert!(worst_deg <= 0.5, "{worst_deg:.3}°");
    let flat = json_file(&c.join("flat.json"));
    assert_eq!(flat["flat_field"]["degree"], 5);
    assert_eq!(flat["dark"], "dark.png");
}

/// Every file under `dir`, recursively.
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(walk(&path));
        } else {
            files.push(path);
        }
    }
    files
}

/// The sample reconstructed by the Rust API and written (no meshes) into `dir/twill`: a texture
/// folder for `mt_texture_open`.
fn sample_texture_folder(dir: &Path) -> (PathBuf, Reconstruction) {
    use microtexture_core::export::{write_reconstruction, ExportOptions};
    use microtexture_core::progress::Timings;
    let capture = Capture::open(&twill_sample()).expect("sample");
    let reconstruction = rust_reconstruction(&capture);
    let folder = dir.join("twill");
    let export = ExportOptions::default();
    write_reconstruction(
        &folder,
        &reconstruction,
        &Timings::default(),
        &export,
        &mut NoProgress,
    )
    .unwrap();
    (folder, reconstruction)
}

#[test]
fn c_remixes_are_the_rust_apis_and_every_misuse_is_named() {
    use microtexture_core::analysis::{analyze, AnalysisOptions};
    use microtexture_core::formats::texture_folder::read_texture;
    use microtexture_core::remix::blend::{blend, Attractor, BlendMethod, Mix};
    use microtexture_core::remix::steer::{steer, Targets};
    use microtexture_core::remix::tile::seamless_tile;
    use microtexture_core::remix::{grow, GrowMethod, SizeMm};
    use microtexture_core::Texture;

    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("remix", scratch.path());
    let (folder, reconstruction) = sample_texture_folder(scratch.path());
    let out = scratch.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let output = run(&exe, &[&folder, &out]);
    let summary = fields(&output, "remix:");
    assert_eq!(summary[2], "0", "{output}");

    // The same calls through the Rust API, from the folder as the C program read it.
    let source = read_texture(&folder).unwrap().downsampled(4).unwrap();
    let heights = |t: &Texture| t.height_field().heights_mm.as_slice().to_vec();
    let check = |tag: &str, expected: &Texture| {
        let c = read_floats(&out.join(format!("{tag}_height.f32")));
        assert_identical(&c, &heights(expected), tag);
        let line = fields(&output, tag);
        let (w, h) = expected.size();
        assert_eq!(line[1..3], [w.to_string(), h.to_string()], "{tag} size");
        assert_eq!(number(&line, "pixel_size_mm"), expected.pixel_size_mm());
    };
    check("source", &source);
    // The preview is the 4 × 4 mean at four times the pixel size.
    assert_eq!(source.size(), (160, 120));
    assert_eq!(
        source.pixel_size_mm(),
        4.0 * reconstruction.texture.pixel_size_mm()
    );

    let (tile, periods) = seamless_tile(&source, true).unwrap();
    check("tile", &tile);
    let d = source.pixel_size_mm();
    let periods_line = fields(&output, "periods");
    assert_eq!(
        number(&periods_line, "x_mm"),
        periods.x_px.map_or(0.0, |p| p * d)
    );
    assert_eq!(
        number(&periods_line, "y_mm"),
        periods.y_px.map_or(0.0, |p| p * d)
    );
    let size_mm = SizeMm {
        width_mm: 7.5,
        height_mm: 6.0,
    };
    for (tag, method) in [
        ("random_phase", GrowMethod::RandomPhase),
        ("quilting", GrowMethod::Quilting),
        ("by_example", GrowMethod::ByExample),
    ] {
        let grown = grow(&source, size_mm, method, 7, None).unwrap();
        // 7.5 × 6 mm at 0.06 mm.
        assert_eq!(grown.size(), (125, 100), "{tag}");
        check(tag, &grown);
    }
    let (blended, used) = blend(&source, &tile, &Mix::Uniform(0.3), None, 3).unwrap();
    check("blend", &blended);
    // MT_BLEND_METHOD_SPECTRAL, MT_BLEND_METHOD_HISTOGRAM.
    let expected_method = match used {
        BlendMethod::Spectral => 1,
        BlendMethod::Histogram => 2,
    };
    assert_eq!(fields(&output, "blended_by"), [expected_method.to_string()]);
    let attractors = vec![
        Attractor {
            x_mm: -1.0,
            y_mm: 0.5,
            radius_mm: 1.5,
        },
        Attractor {
            x_mm: 2.0,
            y_mm: -1.0,
            radius_mm: 1.0,
        },
    ];
    let (attracted, _) = blend(
        &source,
        &tile,
        &Mix::Attractors(attractors),
        Some(BlendMethod::Histogram),
        1,
    )
    .unwrap();
    check("attracted", &attracted);
    let targets = Targets {
        sq_um: Some(5.0),
        ssk: Some(-0.3),
        ..Targets::default()
    };
    let matched = steer(&source, &targets).unwrap();
    check("match", &matched);
    // The achieved roughness, from mt_analyze, is the requested.
    let achieved = fields(&output, "achieved");
    let p = analyze(&matched, &AnalysisOptions::default())
        .unwrap()
        .parameters;
    assert_eq!(number(&achieved, "sq_um"), p.height.sq_um);
    assert!(
        (number(&achieved, "sq_um") - 5.0).abs() <= 0.02 * 5.0,
        "{output}"
    );
    assert!(
        (number(&achieved, "ssk") + 0.3).abs() <= 0.02 * 0.3,
        "{output}"
    );
    // mt_texture_write wrote a texture folder that reads back as the matched texture, with its
    // provenance, the STL and no other mesh.
    let written = out.join("matched");
    assert!(written.join("mesh.stl").is_file() && !written.join("mesh.obj").exists());
    let read_back = read_texture(&written).unwrap();
    assert_identical(&heights(&read_back), &heights(&matched), "matched folder");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(written.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["provenance"]["method"], "remix match", "{report}");
}

/// The u32 values (native byte order) a C test wrote to `path`.
fn read_u32s(path: &Path) -> Vec<u32> {
    std::fs::read(path)
        .expect("raw u32s from the C test")
        .chunks_exact(4)
        .map(|b| u32::from_ne_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

#[test]
fn c_displacement_is_the_rust_apis_keeps_a_box_closed_and_names_every_misuse() {
    use microtexture_core::displace::{
        displace, render_displacement, DisplaceOptions, Mapping, TargetMesh, TileSize,
    };
    use microtexture_core::formats::texture_folder::read_texture;
    use std::collections::HashMap;

    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("displace", scratch.path());
    let (folder, _) = sample_texture_folder(scratch.path());
    let out = scratch.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let output = run(&exe, &[&folder, &out]);
    assert_eq!(fields(&output, "displace:")[2], "0", "{output}");

    let texture = read_texture(&folder).unwrap();
    let box_positions = [
        3., -2., 1., 23., -2., 1., 23., 8., 1., 3., 8., 1., 3., -2., 7., 23., -2., 7., 23., 8., 7.,
        3., 8., 7.,
    ];
    let box_triangles = [
        0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6,
        3, 0, 4, 3, 4, 7,
    ];
    let quad_positions = [0., 0., 0., 12., 0., 0., 12., 8., 0., 0., 8., 0.];
    let quad_uvs = [0., 0., 1.5, 0., 1.5, 1., 0., 1.];
    let mut box_options = DisplaceOptions::new(
        Mapping::Box,
        TileSize {
            width_mm: 4.0,
            height_mm: None,
        },
    );
    box_options.relief_exaggeration = 10.0;
    box_options.max_faces = 40000;
    let mut quad_options = DisplaceOptions::new(
        Mapping::Uv,
        TileSize {
            width_mm: 8.0,
            height_mm: None,
        },
    );
    quad_options.max_faces = 5000;
    quad_options.unit_mm = 10.0;
    let designs = [
        (
            "box",
            TargetMesh::from_arrays(&box_positions, &box_triangles, None).unwrap(),
            box_options,
        ),
        (
            "quad",
            TargetMesh::from_arrays(&quad_positions, &[0, 1, 2, 0, 2, 3], Some(&quad_uvs)).unwrap(),
            quad_options,
        ),
    ];
    for (tag, design, options) in designs {
        let displaced = displace(&design, &texture, &options, &mut NoProgress).unwrap();
        let mesh = displaced.mesh().unwrap();
        let vertices = read_floats(&out.join(format!("{tag}_vertices.raw")));
        let triangles = read_u32s(&out.join(format!("{tag}_triangles.raw")));
        assert_identical(&vertices, mesh.positions_mm.as_flattened(), tag);
        assert_eq!(triangles, mesh.triangles.as_flattened(), "{tag} triangles");
        let line = fields(&output, tag);
        assert_eq!(
            number(&line, "has_uvs"),
            0.0,
            "{tag}: a displaced design has no UVs"
        );
        assert!(
            mesh.triangles.len() > 20 * design.triangles.len(),
            "{tag} refined"
        );
        if tag == "box" {
            // Closed and consistently oriented: every directed edge once, its reverse once.
            let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
            for t in &mesh.triangles {
                for k in 0..3 {
                    *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
                }
            }
            assert!(
                directed
                    .iter()
                    .all(|(&(a, b), &n)| n == 1 && directed.get(&(b, a)) == Some(&1)),
                "the displaced box is watertight and oriented"
            );
            let report = fields(&output, "box_report");
            let r = &displaced.report;
            assert_eq!(number(&report, "passes"), r.passes as f64);
            assert_eq!(number(&report, "longest_edge_mm"), r.longest_edge_mm);
            assert_eq!(
                report[report.len() - 1],
                u8::from(r.stopped_at_face_budget).to_string()
            );
            // The render-time form of the same request.
            let render = render_displacement(&design, &texture, &options).unwrap();
            let line = fields(&output, "box_render");
            let m = &render.mapping;
            assert_eq!(number(&line, "mapping"), 1.0, "MT_MAPPING_BOX");
            for (key, value) in [
                ("origin_x_mm", m.origin_mm[0]),
                ("origin_y_mm", m.origin_mm[1]),
                ("origin_z_mm", m.origin_mm[2]),
                ("z_interval_mm", m.intervals_mm[2][0]),
                ("repeat", m.repeat[0]),
                ("black_mm", render.black_mm),
                ("white_mm", render.white_mm),
                ("tile_width_mm", render.tile_mm[0]),
                ("exact", f64::from(u8::from(m.exact))),
            ] {
                assert_eq!(number(&line, key), value, "box_render {key}");
            }
            // The box's centre, and 10 × the tile's height range.
            assert_eq!(m.origin_mm, [13.0, 3.0, 4.0]);
            let (tile, _) = microtexture_core::remix::tile::seamless_tile(&texture, false).unwrap();
            let heights = tile.height_field().heights_mm.as_slice();
            let lowest = heights.iter().fold(f32::INFINITY, |m, &z| m.min(z));
            assert_eq!(render.black_mm, 10.0 * lowest as f64);
        }
    }
}

#[test]
fn c_printable_solids_are_the_rust_apis_and_their_files_are_what_the_cli_writes() {
    use microtexture_core::formats::texture_folder::read_texture;
    use microtexture_core::mesh::AdaptiveOptions;
    use microtexture_core::print::{solid, write_solid, PrintOptions};

    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("print", scratch.path());
    let (folder, _) = sample_texture_folder(scratch.path());
    let out = scratch.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let output = run(&exe, &[&folder, &out]);
    assert_eq!(fields(&output, "print:")[2], "0", "{output}");

    let texture = read_texture(&folder).unwrap().downsampled(4).unwrap();
    let adaptive = PrintOptions::default();
    let grid = PrintOptions {
        adaptive: None,
        relief_exaggeration: 2.0,
        smallest_feature_mm: Some(0.4),
        ..PrintOptions::default()
    };
    assert_eq!(
        adaptive.adaptive,
        Some(AdaptiveOptions {
            max_error_um: 5.0,
            max_triangles: None,
            above_noise: true,
        }),
        "mt_print_options_default is the library's default"
    );
    let rust = scratch.path().join("rust");
    std::fs::create_dir(&rust).unwrap();
    for (tag, options, file, report) in [
        ("adaptive", adaptive, "solid.3mf", Some("solid.json")),
        ("grid", grid, "solid.stl", None),
    ] {
        let built = solid(&texture, &options, &mut NoProgress).unwrap();
        let vertices = read_floats(&out.join(format!("{tag}_vertices.raw")));
        let triangles = read_u32s(&out.join(format!("{tag}_triangles.raw")));
        assert_identical(&vertices, built.mesh.positions_mm.as_flattened(), tag);
        assert_eq!(
            triangles,
            built.mesh.triangles.as_flattened(),
            "{tag} triangles"
        );
        let line = fields(&output, tag);
        assert_eq!(number(&line, "volume_mm3"), built.volume_mm3, "{tag}");
        assert_eq!(number(&line, "deviation_um"), built.deviation_um, "{tag}");
        assert_eq!(number(&line, "top_triangles"), built.top_triangles as f64);
        // The files are the Rust API's (what `microtexture print` writes): the solid byte for
        // byte, the report but its timings.
        write_solid(
            &rust.join(file),
            report.map(|r| rust.join(r)).as_deref(),
            &built,
            false,
        )
        .unwrap();
        assert_eq!(
            std::fs::read(out.join(file)).unwrap(),
            std::fs::read(rust.join(file)).unwrap(),
            "{file}"
        );
        if let Some(name) = report {
            let without_timings = |dir: &Path| {
                let mut report = json_file(&dir.join(name));
                report.as_object_mut().unwrap().remove("timings_ms");
                report
            };
            assert_eq!(without_timings(&out), without_timings(&rust), "{name}");
            assert_eq!(without_timings(&out)["format"], "microtexture-print/1");
        }
    }
    assert!(!out.join("solid.obj").exists() && !out.join("other.stl").exists());
}

/// A rendered scan of `surface` (320 × 240 under the shipped ring, reconstructed) written into
/// `folder` as `reconstruct` writes one, without meshes.
fn rendered_texture_folder(surface: microtexture_core::sim::Surface, seed: u64, folder: &Path) {
    use microtexture_core::export::{write_reconstruction, ExportOptions, MeshFormats, Outputs};
    use microtexture_core::progress::Timings;
    use microtexture_core::sim::{write_capture, CaptureSpec};
    let capture_folder = folder.with_extension("capture");
    let spec = CaptureSpec {
        surface,
        surface_seed: seed,
        width: 320,
        height: 240,
        ..CaptureSpec::default()
    };
    write_capture(&spec, &capture_folder, false).unwrap();
    let capture = Capture::open(&capture_folder).unwrap();
    let export = ExportOptions {
        outputs: Outputs::ALL.with_meshes_only(MeshFormats::NONE),
        ..ExportOptions::default()
    };
    write_reconstruction(
        folder,
        &rust_reconstruction(&capture),
        &Timings::default(),
        &export,
        &mut NoProgress,
    )
    .unwrap();
}

/// The tab-separated lines of `output` whose first field is `tag`, without it.
fn tabbed<'a>(output: &'a str, tag: &str) -> Vec<Vec<&'a str>> {
    output
        .lines()
        .filter_map(|line| {
            let mut fields = line.split('\t');
            (fields.next() == Some(tag)).then(|| fields.collect())
        })
        .collect()
}

#[test]
fn c_library_records_and_searches_are_the_rust_apis_and_every_misuse_is_named() {
    use microtexture_core::analysis::{analyze, AnalysisOptions};
    use microtexture_core::formats::texture_folder::read_texture;
    use microtexture_core::library::{table, DistanceWeights, Entry, Library, Match, Scan};
    use microtexture_core::sim::Surface;

    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("library", scratch.path());
    let (twill, _) = sample_texture_folder(scratch.path());
    let sand = scratch.path().join("sand");
    let fdm = scratch.path().join("fdm");
    rendered_texture_folder(Surface::Sandpaper, 3, &sand);
    rendered_texture_folder(Surface::FdmLayers, 2, &fdm);
    let out = scratch.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let output = run(&exe, &[&out, &twill, &sand, &fdm]);
    assert_eq!(fields(&output, "library:")[2], "0", "{output}");

    // The same library made through the Rust API, in its own file: the same entries in the same
    // order.
    let mut rust = Library::create(&scratch.path().join("rust.mtlib")).unwrap();
    let entries = [
        (
            &twill,
            Entry {
                material: "khaki twill".into(),
                tags: vec!["woven".into(), "cotton".into()],
                sample: Some(("T1".into(), "2026-03-01".into())),
                ..Entry::default()
            },
        ),
        (
            &sand,
            Entry {
                name: Some("P120".into()),
                material: "sandpaper".into(),
                notes: "aluminium oxide".into(),
                ..Entry::default()
            },
        ),
        (
            &fdm,
            Entry {
                material: "PLA print".into(),
                ..Entry::default()
            },
        ),
    ];
    for (folder, entry) in &entries {
        rust.add(folder, entry).unwrap();
    }
    let added = tabbed(&output, "added");
    assert_eq!(added.len(), 3, "{output}");
    for (line, id) in added.iter().zip(1..) {
        assert_eq!(line[1..], [id.to_string().as_str(), "0"], "{line:?}");
    }

    // Records: the Rust API's, with the key parameters of an analysis of each folder made now and
    // the thumbnail Scan::read makes of it.
    let records = rust.records().unwrap();
    let lines = tabbed(&output, "record");
    let jsons = tabbed(&output, "json");
    assert_eq!((lines.len(), jsons.len()), (3, 3), "{output}");
    for ((line, json), record) in lines.iter().zip(&jsons).zip(&records) {
        let folder = &record.scan.folder;
        let sample = record.sample.clone().unwrap_or(("-".into(), "-".into()));
        let expected = [
            record.id.to_string(),
            record.name.clone(),
            record.material.clone(),
            record.tags.join("|"),
            record.notes.clone(),
            sample.0,
            sample.1,
            folder.display().to_string(),
            record.scan.content_hash.clone(),
            record.scan.size.0.to_string(),
            record.scan.size.1.to_string(),
        ];
        assert_eq!(
            line[..11],
            expected.each_ref().map(String::as_str),
            "{line:?}"
        );
        assert_eq!(line[11].parse::<f64>().unwrap(), record.scan.pixel_size_mm);
        let analysis =
            analyze(&read_texture(folder).unwrap(), &AnalysisOptions::default()).unwrap();
        let (h, s) = (&analysis.parameters.height, &analysis.parameters.spatial);
        let summary = &analysis.spectrum.summary;
        let parameters = [
            h.sa_um,
            h.sq_um,
            h.ssk,
            h.sku,
            h.sz_um,
            analysis.parameters.hybrid.sdq,
            s.sal_mm.unwrap_or(f64::NAN),
            s.str_ratio.unwrap_or(f64::NAN),
            summary.dominant_period_mm,
            summary.lay_direction_deg,
            summary.psd_slope.unwrap_or(f64::NAN),
        ];
        for (text, expected) in line[12..23].iter().zip(parameters) {
            let value: f64 = text.parse().unwrap();
            assert!(
                value == expected
                    || (value - expected).abs() <= 1e-12 * expected.abs()
                    || (value.is_nan() && expected.is_nan()),
                "{}: {value} vs {expected}",
                record.name
            );
        }
        let thumbnail = std::fs::read(out.join(format!("thumbnail_{}.raw", record.id))).unwrap();
        assert_eq!(line[23], thumbnail.len().to_string());
        assert_eq!(thumbnail, Scan::read(folder).unwrap().thumbnail_png);
        // A PNG (its signature and IHDR chunk) of whole blocks of the map, at most 128 pixels
        // on the longer side.
        assert_eq!(thumbnail[..8], *b"\x89PNG\r\n\x1a\n");
        assert_eq!(thumbnail[12..16], *b"IHDR");
        let be = |at: usize| u32::from_be_bytes(thumbnail[at..at + 4].try_into().unwrap()) as usize;
        let (w, h) = record.scan.size;
        let block = w.max(h).div_ceil(128);
        assert_eq!((be(16), be(20)), (w / block, h / block), "{}", record.name);
        let mut shown: serde_json::Value = serde_json::from_str(json[0]).unwrap();
        let mut expected = record.to_json();
        for value in [&mut shown, &mut expected] {
            value.as_object_mut().unwrap().remove("added_utc");
        }
        assert_eq!(shown, expected, "{}", record.name);
    }
    let texture = tabbed(&output, "texture");
    let twill_texture = read_texture(&twill).unwrap();
    let (min, max) = twill_texture.height_field().range_mm();
    let (w, h) = twill_texture.size();
    let numbers: Vec<f64> = texture[0].iter().map(|t| t.parse().unwrap()).collect();
    assert_eq!(
        numbers,
        [
            w as f64,
            h as f64,
            twill_texture.pixel_size_mm(),
            min as f64,
            max as f64
        ],
        "the twill record's texture is its folder's"
    );

    // Searches: the Rust API's on its own library, distances bit for bit, the reasons word for
    // word; like the folder and like the record's texture alike.
    let check = |how: &str, expected: &[Match]| {
        let lines: Vec<_> = tabbed(&output, "match")
            .into_iter()
            .filter(|l| l[0] == how)
            .collect();
        assert_eq!(lines.len(), expected.len(), "{how}: {output}");
        for (line, m) in lines.iter().zip(expected) {
            assert_eq!(
                line[2..5],
                [m.id.to_string().as_str(), &m.name, &m.material],
                "{how}"
            );
            let numbers: Vec<f64> = line[5..8].iter().map(|t| t.parse().unwrap()).collect();
            assert_eq!(
                numbers,
                [m.distance, m.geometry_distance, m.colour_distance],
                "{how} {}",
                m.name
            );
            assert_eq!(line[8], m.reasons.join("|"), "{how} {}", m.name);
        }
    };
    let weights = DistanceWeights::default();
    let like_twill = rust.search_like(&twill, 2, &weights).unwrap();
    assert_eq!(like_twill.len(), 2);
    assert!(
        like_twill.iter().all(|m| m.name != "twill"),
        "itself left out"
    );
    check("folder", &like_twill);
    check("texture", &like_twill);
    let geometry = DistanceWeights {
        colour: 0.0,
        ..weights
    };
    let like_sand = rust.search_like(&sand, 9, &geometry).unwrap();
    assert!(like_sand.iter().all(|m| m.colour_distance == 0.0));
    check("geometry", &like_sand);

    // The exports are the Rust API's but for the time each record was added.
    let without_added = |text: &str| -> Vec<String> {
        assert!(!text.contains('"'), "no quoted field here");
        text.lines()
            .map(|line| {
                let mut cells: Vec<&str> = line.split(',').collect();
                cells.remove(5);
                cells.join(",")
            })
            .collect()
    };
    let csv = std::fs::read_to_string(out.join("records.csv")).unwrap();
    assert!(csv.starts_with("name,material,tags,sample,date,added_utc,"));
    assert_eq!(without_added(&csv), without_added(&table::csv(&records)));
    let mut exported = json_file(&out.join("records.json"));
    let mut expected = table::json(&records);
    for value in [&mut exported, &mut expected] {
        for record in value["records"].as_array_mut().unwrap() {
            record.as_object_mut().unwrap().remove("added_utc");
        }
    }
    assert_eq!(exported, expected);

    // The C program removed P120: the file holds the other two.
    let names: Vec<String> = Library::open(&out.join("swatches.mtlib"))
        .unwrap()
        .list()
        .unwrap()
        .into_iter()
        .map(|s| s.name)
        .collect();
    assert_eq!(names, ["fdm", "twill"]);
}

/// The README's C example (`tests/c/readme.c`, which `tests/docs.rs` holds equal to the
/// README's block) prints what the Rust API finds for the sample.
#[test]
fn c_an_instrument_file_with_non_square_pixels_opens_with_both_spacings() {
    use microtexture_core::formats::source::{open_complete_texture, OpenOptions};
    use microtexture_core::formats::{x3p, InstrumentFormat, Metadata, Topography};

    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("instrument", scratch.path());
    // An X3P of 37 × 23 points, 2.5 µm apart along x and 7.5 µm along y, a tilted and curved
    // non-symmetric relief with three non-measured points.
    let (w, h) = (37, 23);
    let heights_m = microtexture_core::grid::Grid::from_fn(w, h, |c, r| {
        if [(3, 4), (20, 11), (36, 22)].contains(&(c, r)) {
            return f64::NAN;
        }
        let (x, y) = (c as f64 * 2.5e-6, r as f64 * 7.5e-6);
        1e-6 * (0.3 + 20.0 * x * 1e3 - 7.0 * (y * 1e3).powi(2) + (0.7 * c as f64).sin())
    });
    let file = scratch.path().join("non-square.x3p");
    let topography = Topography {
        heights_m,
        dx_m: 2.5e-6,
        dy_m: 7.5e-6,
        metadata: Metadata::new(InstrumentFormat::X3p),
        warnings: Vec::new(),
    };
    x3p::write(&file, &topography).unwrap();
    let out = scratch.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let output = run(&exe, &[&file, &out]);
    assert!(
        output.contains("instrument: 6 checks, 0 failures"),
        "{output}"
    );

    let info = &tabbed(&output, "info")[0];
    let number = |i: usize| info[i].parse::<f64>().unwrap();
    assert_eq!(info[..2], ["37", "23"], "{output}");
    // The file's spacings, in mm: x3p stores metres.
    assert!((number(2) - 0.0025).abs() < 1e-15, "{output}");
    assert!((number(3) - 0.0075).abs() < 1e-15, "{output}");
    let (rust, _) = open_complete_texture(&file, &OpenOptions::default()).unwrap();
    let field = rust.height_field();
    assert_eq!(field.spacing_mm(), (number(2), number(3)));
    let (min, max) = field.range_mm();
    assert_eq!((number(4), number(5)), (min as f64, max as f64));
    // The measured points are the file's (µm to mm, to float32), the others filled.
    let c_heights = read_floats(&out.join("texture_height.raw"));
    assert_identical(&c_heights, field.heights_mm.as_slice(), "height");
    for (i, (&ours, &file)) in c_heights
        .iter()
        .zip(topography.heights_m.as_slice())
        .enumerate()
    {
        if file.is_nan() {
            assert!(ours.is_finite(), "point {i} filled");
        } else {
            let expected = file * 1e3;
            assert!(
                (ours as f64 - expected).abs() <= 1e-6 * expected.abs().max(1e-3),
                "point {i}: {ours} mm vs the file's {expected} mm"
            );
        }
    }
}

#[test]
fn c_reflectance_maps_are_the_rust_apis_and_only_a_fitted_texture_has_them() {
    use microtexture_core::sim::elevations::Device;
    use microtexture_core::sim::relighting::{self, CASES};
    use microtexture_core::sim::write_capture;

    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("reflectance", scratch.path());
    // A rendered glossy material (GGX, roughness 0.5) under the 8-LED ring, small enough to
    // reconstruct twice in a moment.
    let case = CASES
        .iter()
        .find(|c| c.name == "abrasive ggx 0.3@30")
        .expect("a relighting case");
    let folder = scratch.path().join("capture");
    write_capture(
        &relighting::spec(case, Device::OneRing, (96, 72)).unwrap(),
        &folder,
        false,
    )
    .unwrap();
    let out = scratch.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let output = run(&exe, &[&folder, &out]);
    assert!(
        output.contains("reflectance: 12 checks, 0 failures"),
        "{output}"
    );
    assert_eq!(
        tabbed(&output, "maps")[0],
        ["96", "72", "1", "1"],
        "{output}"
    );

    let options = ReconstructOptions {
        reflectance: true,
        ..ReconstructOptions::default()
    };
    let rust = reconstruct(&Capture::open(&folder).unwrap(), &options, &mut NoProgress).unwrap();
    let maps = rust.texture.reflectance().expect("the fit's maps");
    let read = |what: &str| read_floats(&out.join(format!("reflectance_{what}.raw")));
    assert_identical(&read("roughness"), maps.roughness().as_slice(), "roughness");
    assert_identical(&read("specular"), maps.specular().as_slice(), "specular");
    assert_identical(
        &read("confidence"),
        maps.confidence().unwrap().as_slice(),
        "confidence",
    );
    assert_identical(
        &read("albedo"),
        rust.texture.albedo().as_slice().as_flattened(),
        "albedo",
    );
    // Not the matte fallback: the glossy material shows its lobe (the truth's roughness is
    // 0.5) nearly everywhere.
    let mut roughness = read("roughness");
    roughness.sort_by(f32::total_cmp);
    let median = roughness[roughness.len() / 2];
    assert!((median - 0.5).abs() < 0.075, "median roughness {median}");
    let specular = read("specular");
    let lobed = specular.iter().filter(|&&f| f > 0.0).count();
    assert!(
        lobed * 10 >= specular.len() * 9,
        "{lobed} of {} with F₀ > 0",
        specular.len()
    );
}

#[test]
fn the_readme_c_example_prints_the_rust_apis_numbers() {
    use microtexture_core::analysis::{analyze, AnalysisOptions};
    let scratch = tempfile::tempdir().unwrap();
    let exe = compile("readme", scratch.path());
    let sample = twill_sample();
    let output = run(&exe, &[&sample]);
    let scan = rust_reconstruction(&Capture::open(&sample).unwrap());
    let texture = &scan.texture;
    let heights = texture.height_field().heights_mm.as_slice();
    let low = heights.iter().copied().fold(f32::INFINITY, f32::min);
    let high = heights.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let p = analyze(texture, &AnalysisOptions::default())
        .unwrap()
        .parameters;
    let (width, height) = texture.size();
    let expected = format!(
        "{width}×{height} px at {} mm/px, height {low:.4} to {high:.4} mm\n\
         Sa {:.2} µm, Sq {:.2} µm, Sdq {:.3}\n",
        texture.pixel_size_mm(),
        p.height.sa_um,
        p.height.sq_um,
        p.hybrid.sdq
    );
    assert_eq!(output, expected);
}
