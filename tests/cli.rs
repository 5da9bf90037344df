//! End-to-end tests of the `microtexture` binary: the shipped sample, the outputs' readers, and
//! every user error path (clear message naming the file/field, non-zero exit, no panic, no
//! partial output).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use microtexture_e2e::{copy_twill_sample, python_with_scipy, twill_sample, workspace};

fn microtexture(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_microtexture"))
        .args(args)
        .output()
        .expect("run microtexture")
}

/// Runs `microtexture` and fails the test, showing its stderr, unless it succeeds.
fn microtexture_ok(args: &[&str]) -> Output {
    let result = microtexture(args);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    result
}

fn path(p: &Path) -> &str {
    p.to_str().expect("UTF-8 path")
}

/// Copies the shipped sample into a scratch folder so a test can break it.
fn sample_copy(dir: &Path) -> PathBuf {
    let copy = dir.join("capture");
    copy_twill_sample(&copy);
    copy
}

fn edit_manifest(capture: &Path, edit: impl FnOnce(&mut serde_json::Value)) {
    let file = capture.join("capture.json");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    edit(&mut manifest);
    std::fs::write(&file, manifest.to_string()).unwrap();
}

/// Runs `reconstruct` on a broken capture and checks the failure is clean.
fn assert_fails_cleanly(capture: &Path, expected_in_message: &[&str]) {
    let out = capture.parent().unwrap().join("out");
    let result = microtexture(&["reconstruct", path(capture), "--out", path(&out), "--quiet"]);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        !result.status.success(),
        "expected failure, stderr: {stderr}"
    );
    assert_eq!(result.status.code(), Some(1), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    for needle in expected_in_message {
        assert!(stderr.contains(needle), "`{needle}` not in: {stderr}");
    }
    assert!(!out.exists(), "a failed run left {}", out.display());
}

#[test]
fn shipped_sample_reconstructs_into_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    microtexture_ok(&[
        "reconstruct",
        path(&twill_sample()),
        "--out",
        path(&out),
        "--reflectance",
        "--quiet",
    ]);
    for name in microtexture::export::OUTPUT_FILES {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            name.starts_with('.').then_some(name)
        })
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");

    // Existing outputs are replaced only with --force.
    let again = microtexture(&[
        "reconstruct",
        path(&twill_sample()),
        "--out",
        path(&out),
        "--quiet",
    ]);
    assert_eq!(again.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    let forced = microtexture(&[
        "reconstruct",
        path(&twill_sample()),
        "--out",
        path(&out),
        "--quiet",
        "--force",
    ]);
    assert!(forced.status.success());
}

#[test]
fn meshes_and_outputs_select_the_files_and_the_report_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let sample = twill_sample();
    let reconstruct = |extra: &[&str]| {
        let mut args = vec!["reconstruct", path(&sample), "--out", path(&out), "--quiet"];
        args.extend(extra);
        microtexture_ok(&args);
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap())
                .unwrap();
        let mut on_disk: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        on_disk.sort();
        let mut listed: Vec<String> = report["outputs"]
            .as_array()
            .expect("report.json lists its outputs")
            .iter()
            .map(|name| name.as_str().unwrap().to_owned())
            .collect();
        listed.sort();
        assert_eq!(listed, on_disk, "report.json and the folder disagree");
        (report, on_disk)
    };
    // The default writes every mesh and no specular maps (the reflectance fit is asked for by
    // `--reflectance`); `--meshes none --force` replaces the set with the maps only, and the
    // earlier meshes go with the old set.
    let (report, on_disk) = reconstruct(&[]);
    let reflectance_files = [
        "roughness.png",
        "specular.png",
        "orm.png",
        "reflectance.tiff",
    ];
    let expected: Vec<&str> = microtexture::export::OUTPUT_FILES
        .iter()
        .copied()
        .filter(|name| !reflectance_files.contains(name))
        .collect();
    assert_eq!(on_disk.len(), expected.len(), "{on_disk:?}");
    assert!(expected
        .iter()
        .all(|name| on_disk.iter().any(|n| n == name)));
    assert_eq!(report["provenance"]["parameters"]["reflectance"], false);
    assert_eq!(
        report["mesh"]["formats"],
        serde_json::json!(["obj", "ply", "stl"])
    );
    let (report, on_disk) = reconstruct(&["--meshes", "none", "--force"]);
    assert!(
        on_disk.iter().all(|name| !name.starts_with("mesh.")),
        "{on_disk:?}"
    );
    assert!(report["mesh"].is_null(), "{}", report["mesh"]);
    for map in ["height.tiff", "normals.png", "albedo.png", "preview.png"] {
        assert!(
            on_disk.contains(&map.to_owned()),
            "{map} missing: {on_disk:?}"
        );
    }
    let (_, on_disk) = reconstruct(&["--meshes", "ply", "--force"]);
    assert!(on_disk.contains(&"mesh.ply".to_owned()) && !on_disk.contains(&"mesh.obj".to_owned()));
    // `--outputs` picks files and groups, `-` leaves one out, `--meshes` narrows the meshes.
    let (report, on_disk) = reconstruct(&[
        "--outputs",
        "maps,-height.png,meshes,analysis",
        "--meshes",
        "obj,stl",
        "--force",
    ]);
    assert_eq!(
        on_disk,
        [
            "albedo.png",
            "height.tiff",
            "mesh.mtl",
            "mesh.obj",
            "mesh.stl",
            "normals.png",
            "normals.tiff",
            "report.json"
        ]
    );
    assert_eq!(report["analysis"]["format"], "microtexture-analysis/1");
    let (report, on_disk) = reconstruct(&["--outputs", "-all", "--force"]);
    assert_eq!(on_disk, ["report.json"]);
    assert!(report["analysis"].is_null() && report["mesh"].is_null());

    // A usage error: clap's exit code 2.
    let refused = microtexture(&[
        "reconstruct",
        path(&sample),
        "--out",
        path(&dir.path().join("refused")),
        "--outputs",
        "maps,fbx",
    ]);
    assert_eq!(refused.status.code(), Some(2));
    let message = String::from_utf8_lossy(&refused.stderr);
    for expected in ["--outputs", "`fbx`", "height.tiff", "meshes"] {
        assert!(message.contains(expected), "{expected} not in: {message}");
    }
    assert!(!dir.path().join("refused").exists());
}

/// Runs `microtexture` with `RAYON_NUM_THREADS=threads` (a run that deadlocks on one thread
/// shows as this test running on and on, which the test harness reports).
fn microtexture_on_threads(threads: usize, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_microtexture"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads.to_string())
        .output()
        .expect("run microtexture")
}

#[test]
fn results_are_identical_on_one_thread_and_on_many() {
    let dir = tempfile::tempdir().unwrap();
    let sample = twill_sample();
    let outputs: Vec<PathBuf> = [1, 3]
        .iter()
        .map(|&threads| {
            let out = dir.path().join(format!("out-{threads}"));
            let result = microtexture_on_threads(
                threads,
                &["reconstruct", path(&sample), "--out", path(&out), "--quiet"],
            );
            assert!(
                result.status.success(),
                "{}",
                String::from_utf8_lossy(&result.stderr)
            );
            out
        })
        .collect();
    for name in [
        "height.tiff",
        "normals.tiff",
        "residual.tiff",
        "mesh.ply",
        "normals.png",
    ] {
        let (a, b) = (
            std::fs::read(outputs[0].join(name)).unwrap(),
            std::fs::read(outputs[1].join(name)).unwrap(),
        );
        assert!(a == b, "{name} differs between 1 and 3 threads");
    }
}

#[test]
fn manifest_errors_name_the_field() {
    type Edit = fn(&mut serde_json::Value);
    let cases: Vec<(&str, Edit, Vec<&str>)> = vec![
        (
            "zero pixel size",
            |m| m["pixel_size_mm"] = 0.0.into(),
            vec!["capture.json", "pixel_size_mm", "positive"],
        ),
        (
            "negative pixel size",
            |m| m["pixel_size_mm"] = (-0.015).into(),
            vec!["pixel_size_mm"],
        ),
        (
            "absurd pixel size",
            |m| m["pixel_size_mm"] = 1e308.into(),
            vec!["capture.json", "pixel_size_mm", "at most 1000"],
        ),
        (
            "missing pixel size",
            |m| {
                m.as_object_mut().unwrap().remove("pixel_size_mm");
            },
            vec!["missing field `pixel_size_mm`"],
        ),
        (
            "wrong format",
            |m| m["format"] = "microtexture-capture/9".into(),
            vec!["format", "microtexture-capture/1"],
        ),
        (
            "bad encoding",
            |m| m["encoding"] = "gamma".into(),
            vec!["encoding", "srgb"],
        ),
        (
            "bad ring radius",
            |m| m["ring"]["radius_mm"] = "ten".into(),
            vec!["ring.radius_mm"],
        ),
        (
            "image count",
            |m| {
                m["ring"]["images"].as_array_mut().unwrap().pop();
            },
            vec!["ring.images", "8 image file names"],
        ),
        (
            "two light models",
            |m| m["lights"] = serde_json::json!([]),
            vec!["exactly one light model"],
        ),
        (
            "no light model",
            |m| {
                m.as_object_mut().unwrap().remove("ring");
            },
            vec!["`lights`"],
        ),
    ];
    for (name, edit, needles) in cases {
        let dir = tempfile::tempdir().unwrap();
        let capture = sample_copy(dir.path());
        edit_manifest(&capture, edit);
        eprintln!("case: {name}");
        assert_fails_cleanly(&capture, &needles);
    }
    let point_light_cases = [
        (
            "negative LED intensity",
            serde_json::json!({"image": "led_0.png", "position_mm": [10, 0, 20], "intensity": -1}),
            ["point_lights[0].intensity", "positive"],
        ),
        (
            "LED below the sample",
            serde_json::json!({"image": "led_0.png", "position_mm": [10, 0, -20]}),
            ["point_lights[0].position_mm", "z > 0"],
        ),
    ];
    for (name, entry, needles) in point_light_cases {
        let dir = tempfile::tempdir().unwrap();
        let capture = sample_copy(dir.path());
        edit_manifest(&capture, |m| {
            m.as_object_mut().unwrap().remove("ring");
            m["point_lights"] = serde_json::json!([entry]);
        });
        eprintln!("case: {name}");
        assert_fails_cleanly(&capture, &needles);
    }
}

#[test]
fn light_set_errors_are_explained() {
    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    let distant = |directions: &[[f64; 3]]| {
        serde_json::Value::Array(
            directions
                .iter()
                .enumerate()
                .map(|(k, d)| serde_json::json!({"image": format!("led_{k}.png"), "direction": d}))
                .collect(),
        )
    };
    let two = distant(&[[0.5, 0.0, 0.866_025_4], [0.0, 0.5, 0.866_025_4]]);
    edit_manifest(&capture, |m| {
        m.as_object_mut().unwrap().remove("ring");
        m["lights"] = two;
    });
    assert_fails_cleanly(&capture, &["2 light(s)", "at least 3"]);

    // Three lights in one plane through the origin: rank 2.
    let coplanar = distant(&[[0.6, 0.0, 0.8], [-0.6, 0.0, 0.8], [0.0, 0.0, 1.0]]);
    edit_manifest(&capture, |m| m["lights"] = coplanar);
    assert_fails_cleanly(&capture, &["degenerate", "coplanar"]);

    let not_unit = distant(&[[0.6, 0.0, 0.9], [-0.6, 0.0, 0.8], [0.0, 0.6, 0.8]]);
    edit_manifest(&capture, |m| m["lights"] = not_unit);
    assert_fails_cleanly(&capture, &["lights[0].direction", "unit vector"]);

    let below = distant(&[[0.6, 0.0, 0.8], [-0.6, 0.0, 0.8], [0.0, 0.6, -0.8]]);
    edit_manifest(&capture, |m| m["lights"] = below);
    assert_fails_cleanly(&capture, &["lights[2].direction", "z > 0"]);

    edit_manifest(&capture, |m| {
        m["lights"][1]["direction"] = serde_json::json!([1.0, null, 0.0])
    });
    assert_fails_cleanly(&capture, &["lights[1].direction", "[x, y, z]"]);
}

#[test]
fn image_errors_name_the_image() {
    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    std::fs::remove_file(capture.join("led_3.png")).unwrap();
    assert_fails_cleanly(&capture, &["led_3.png"]);

    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    let png = std::fs::read(capture.join("led_2.png")).unwrap();
    std::fs::write(capture.join("led_2.png"), &png[..png.len() / 2]).unwrap();
    assert_fails_cleanly(&capture, &["led_2.png", "decode"]);

    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    image::RgbImage::new(320, 240)
        .save(capture.join("led_5.png"))
        .unwrap();
    assert_fails_cleanly(&capture, &["led_5.png", "320×240", "one size"]);

    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    image::GrayImage::new(640, 480)
        .save(capture.join("led_4.png"))
        .unwrap();
    assert_fails_cleanly(&capture, &["led_4.png", "all grey or all RGB"]);

    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    image::RgbImage::new(64, 48)
        .save(capture.join("dark.png"))
        .unwrap();
    edit_manifest(&capture, |m| m["dark"] = "dark.png".into());
    assert_fails_cleanly(&capture, &["dark.png", "64×48", "one size"]);

    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    std::fs::write(capture.join("capture.json"), "{ not json").unwrap();
    assert_fails_cleanly(&capture, &["capture.json", "not valid JSON"]);

    let dir = tempfile::tempdir().unwrap();
    assert_fails_cleanly(
        &dir.path().join("no-such-capture"),
        &["no-such-capture", "not found"],
    );
}

#[test]
fn unknown_manifest_fields_warn_but_do_not_fail() {
    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    edit_manifest(&capture, |m| m["operator"] = "alice".into());
    let out = dir.path().join("out");
    let result = microtexture(&["reconstruct", path(&capture), "--out", path(&out)]);
    assert!(result.status.success());
    assert!(String::from_utf8_lossy(&result.stderr).contains("unknown field `operator` ignored"));
}

#[test]
fn synth_command_writes_a_capture_the_reconstructor_reads() {
    let dir = tempfile::tempdir().unwrap();
    let capture = dir.path().join("fdm");
    microtexture_ok(&[
        "synth",
        "--out",
        path(&capture),
        "--surface",
        "fdm",
        "--width",
        "96",
        "--height",
        "64",
        "--lights",
        "distant",
        "--encoding",
        "linear",
        "--bit-depth",
        "16",
    ]);
    assert!(capture.join("ground_truth/height.tiff").is_file());
    let out = dir.path().join("out");
    microtexture_ok(&[
        "reconstruct",
        path(&capture),
        "--out",
        path(&out),
        "--quiet",
        "--mesh-step",
        "3",
    ]);
    let bad = microtexture(&[
        "synth",
        "--out",
        path(&dir.path().join("x")),
        "--bit-depth",
        "12",
    ]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--bit-depth"));
}

#[test]
#[ignore = "needs python3 with numpy and scipy (see README: Test data)"]
fn numpy_reference_computes_the_same_height_field() {
    // The bench runs an independent numpy/scipy implementation of the same algorithm on the same
    // input and reports how far its height field is from ours.
    python_with_scipy().expect("python3 with numpy and scipy (pip install numpy scipy)");
    let script = workspace().join("bench/numpy_reference.py");
    let result = microtexture_ok(&[
        "bench",
        "--sizes",
        "200x150",
        "--repeat",
        "1",
        "--json",
        "--python-script",
        path(&script),
    ]);
    let row: serde_json::Value = serde_json::from_slice(&result.stdout).unwrap();
    let disagreement = row["numpy_height_disagreement"]
        .as_f64()
        .expect("numpy ran");
    assert!(
        disagreement < 1e-4,
        "heights differ by {disagreement} of the range"
    );
}

#[test]
fn bench_without_its_oracle_says_why_in_one_line_and_finds_the_script_from_the_working_tree() {
    let bench = |dir: &Path, pythonpath: &Path| {
        let result = Command::new(env!("CARGO_BIN_EXE_microtexture"))
            .args(["bench", "--sizes", "48x32", "--repeat", "1", "--json"])
            .current_dir(dir)
            .env("PYTHONPATH", pythonpath)
            .output()
            .expect("run microtexture bench");
        let stderr = String::from_utf8_lossy(&result.stderr).into_owned();
        assert!(result.status.success(), "{stderr}");
        let row: serde_json::Value = serde_json::from_slice(&result.stdout).unwrap();
        assert!(row["numpy_ms"].is_null(), "the baseline ran: {row}");
        stderr
    };
    // A Python whose scipy import fails, however the machine is set up.
    let scratch = tempfile::tempdir().unwrap();
    let no_scipy = scratch.path().join("no-scipy");
    std::fs::create_dir(&no_scipy).unwrap();
    std::fs::write(
        no_scipy.join("sitecustomize.py"),
        "import sys\n\
         class Block:\n    \
             def find_spec(self, name, path=None, target=None):\n        \
                 if name.split('.')[0] == 'scipy':\n            \
                     raise ModuleNotFoundError(\"No module named 'scipy'\")\n\
         sys.meta_path.insert(0, Block())\n",
    )
    .unwrap();
    // Run from a sub-folder of the source tree: the script is found above it.
    let stderr = bench(&workspace().join("samples"), &no_scipy);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with("note: numpy baseline skipped")
            && (stderr.contains("scipy") || stderr.contains("numpy") || stderr.contains("python3"))
            && !stderr.contains("Traceback"),
        "{stderr}"
    );
    // Outside any source tree there is no script, whatever the binary was built from.
    let stderr = bench(scratch.path(), &no_scipy);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("no bench/numpy_reference.py in the current folder or above it"),
        "{stderr}"
    );
}

#[test]
#[ignore = "needs ../shared (see README: Test data)"]
fn chrome_ball_calibration_plugs_into_a_capture_and_reconstructs_the_grey_ball() {
    let shared = microtexture_e2e::shared_data()
        .expect("../shared/ with the UW images (see README: Test data)");
    let uw = shared.join("data/uw-psm");
    let dir = tempfile::tempdir().unwrap();
    let calibration = dir.path().join("calibration.json");
    microtexture_ok(&[
        "calibrate",
        "lights",
        path(&uw.join("chrome")),
        "--mask",
        path(&uw.join("chrome/chrome.mask.png")),
        "--out",
        path(&calibration),
    ]);
    let calibration: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&calibration).unwrap()).unwrap();
    assert_eq!(calibration["format"], "microtexture-calibration/1");

    // The `lights` array goes into a capture of the grey ball under the same lights, unchanged
    // but for the image names (chrome.N.png → the grey ball's gray.N.png, copied beside it: a
    // capture reads only its own folder).
    let capture = dir.path().join("gray");
    std::fs::create_dir(&capture).unwrap();
    let mut lights = calibration["lights"].clone();
    for light in lights.as_array_mut().unwrap() {
        let name = light["image"].as_str().unwrap().replace("chrome", "gray");
        std::fs::copy(uw.join("gray").join(&name), capture.join(&name)).unwrap();
        light["image"] = name.into();
    }
    assert_eq!(lights.as_array().unwrap().len(), 12);
    let manifest = serde_json::json!({
        "format": "microtexture-capture/1", "pixel_size_mm": 1.0, "encoding": "linear", "lights": lights,
    });
    std::fs::write(capture.join("capture.json"), manifest.to_string()).unwrap();
    let out = dir.path().join("out");
    microtexture_ok(&[
        "reconstruct",
        path(&capture),
        "--out",
        path(&out),
        "--quiet",
        "--mesh-step",
        "4",
    ]);

    // Ground truth: the sphere of the grey ball's silhouette; error inside 85 % of its radius.
    let normals =
        microtexture::formats::maps::read_tiff_rgb_grid(&out.join("normals.tiff")).unwrap();
    let mask = image::open(uw.join("gray/gray.mask.png"))
        .unwrap()
        .into_luma8();
    let (w, h) = (mask.width() as usize, mask.height() as usize);
    let mask: Vec<u8> = mask.into_raw();
    let circle =
        microtexture::calibrate::fit_circle(microtexture::calibrate::Silhouette::Mask(&mask), w, h)
            .unwrap();
    let [cx, cy] = circle.centre_px;
    let (mut sum, mut count) = (0.0, 0usize);
    for row in 0..h {
        for col in 0..w {
            let (x, y) = (
                (col as f64 + 0.5 - cx) / circle.radius_px,
                -(row as f64 + 0.5 - cy) / circle.radius_px,
            );
            if x * x + y * y > 0.85f64.powi(2) {
                continue;
            }
            let truth = [x, y, (1.0 - x * x - y * y).sqrt()];
            let n = normals.get(col, row);
            let dot: f64 = (0..3).map(|c| n[c] as f64 * truth[c]).sum();
            sum += dot.clamp(-1.0, 1.0).acos().to_degrees();
            count += 1;
        }
    }
    let error = sum / count as f64;
    eprintln!("grey ball with the CLI's calibrated lights: {error:.2}° over {count} pixels");
    assert!(error <= 4.7, "mean angular error {error}°");
}

/// Mean normal error (degrees, 4-px border excluded) of `normals.tiff` in `out` against the
/// ground truth of `capture`.
fn normal_error_deg(out: &Path, capture: &Path) -> f64 {
    use microtexture::formats::maps::read_tiff_rgb_grid;
    let estimate = read_tiff_rgb_grid(&out.join("normals.tiff")).unwrap();
    let truth = read_tiff_rgb_grid(&capture.join("ground_truth/normals.tiff")).unwrap();
    microtexture_e2e::mean_angular_error_deg(&estimate, &truth, 4)
}

/// The device as built: LEDs up to ~0.5 mm off the drawn ring, ±20 % brightness, a cos^1.5
/// emission lobe, 25 % vignetting, and ambient light (so every capture has a dark frame).
const DEVICE: [&str; 10] = [
    "--ring-jitter-mm",
    "0.3",
    "--led-gain-spread",
    "0.2",
    "--led-lobe-exponent",
    "1.5",
    "--vignetting",
    "0.25",
    "--seed",
    "7",
];

fn synth_device(out: &Path, extra: &[&str]) {
    let mut args = vec!["synth", "--out", path(out)];
    args.extend(DEVICE);
    args.extend(extra);
    microtexture_ok(&args);
}

#[test]
fn calibrated_profile_recovers_led_positions_and_its_flat_field_fixes_the_normals() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 1. The chrome ball at four places: LED positions.
    let places = ["-2.6,1.5", "2.6,-1.5", "2.6,1.5", "-2.6,-1.5"];
    let balls: Vec<PathBuf> = (0..places.len())
        .map(|i| d.join(format!("ball_{i}")))
        .collect();
    for (ball, place) in balls.iter().zip(places) {
        synth_device(ball, &[&format!("--chrome-ball-at-mm={place}")]);
    }
    let profile = d.join("profile.json");
    let mut args = vec!["calibrate", "ring"];
    args.extend(balls.iter().map(|b| path(b)));
    args.extend([
        "--ball-diameter-mm",
        "3",
        "--pixel-size-mm",
        "0.015",
        "--dark",
        "dark.png",
        "--profile",
        path(&profile),
    ]);
    microtexture_ok(&args);
    assert!(d.join("calibration.json").is_file());
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let truth = read(&balls[0].join("capture.json"));
    let calibrated = read(&profile);
    assert_eq!(calibrated["format"], "microtexture-profile/1");
    let position = |v: &serde_json::Value| -> [f64; 3] {
        let p = v["position_mm"].as_array().unwrap();
        [0, 1, 2].map(|i| p[i].as_f64().unwrap())
    };
    let worst = truth["point_lights"]
        .as_array()
        .unwrap()
        .iter()
        .zip(calibrated["point_lights"].as_array().unwrap())
        .map(|(t, c)| {
            let (t, c) = (position(t), position(c));
            ((t[0] - c[0]).powi(2) + (t[1] - c[1]).powi(2) + (t[2] - c[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    eprintln!("LED positions from 8-bit sRGB chrome-ball images: worst {worst:.3} mm off");
    assert!(worst <= 0.3, "{worst:.3} mm");

    // 2. A white card under ambient light: the flat field, written into the profile.
    let without_flat = d.join("without-flat.json");
    std::fs::copy(&profile, &without_flat).unwrap();
    let white = d.join("white");
    synth_device(
        &white,
        &["--surface", "white-card", "--dark", "--ambient", "0.02"],
    );
    microtexture_ok(&[
        "calibrate",
        "flat",
        path(&white),
        "--profile",
        path(&profile),
        "--in-place",
    ]);
    assert!(
        read(&profile)["flat_field"]["coefficients"]
            .as_array()
            .unwrap()
            .len()
            == 8
    );

    // 3. A twill scanned with the device, reconstructed with each profile.
    let twill = d.join("twill");
    synth_device(&twill, &["--dark", "--ambient", "0.02"]);
    let errors: Vec<f64> = [&profile, &without_flat]
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let out = d.join(format!("out_{i}"));
            microtexture_ok(&[
                "reconstruct",
                path(&twill),
                "--profile",
                path(p),
                "--out",
                path(&out),
                "--quiet",
            ]);
            normal_error_deg(&out, &twill)
        })
        .collect();
    let nominal = d.join("out_nominal");
    // The same images as the drawn ring with equal LEDs (what an uncalibrated user gets).
    edit_manifest(&twill, |m| {
        let images = m["point_lights"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l["image"].clone())
            .collect::<Vec<_>>();
        m.as_object_mut().unwrap().remove("point_lights");
        m["ring"] = serde_json::json!({
            "count": 8, "radius_mm": 10.25, "height_mm": 20.0, "images": images
        });
    });
    microtexture_ok(&[
        "reconstruct",
        path(&twill),
        "--out",
        path(&nominal),
        "--quiet",
    ]);
    let uncalibrated = normal_error_deg(&nominal, &twill);
    eprintln!(
        "twill normals: {:.3}° with the calibrated profile, {:.3}° without its flat field, {uncalibrated:.3}° with the drawn ring",
        errors[0], errors[1]
    );
    assert!(errors[0] < 1.0, "{:.3}°", errors[0]);
    assert!(
        errors[1] > 2.0 * errors[0],
        "flat field gained too little: {errors:?}"
    );
}

/// Runs a failing command and returns its stderr, checking the failure is clean.
fn failure_message(args: &[&str]) -> String {
    let result = microtexture(args);
    let stderr = String::from_utf8_lossy(&result.stderr).into_owned();
    assert_eq!(result.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "panic: {stderr}");
    stderr
}

#[test]
fn bad_calibration_inputs_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ball = d.join("ball");
    microtexture_ok(&["synth", "--chrome-ball-at-mm=0,0", "--out", path(&ball)]);
    let copy_images = |to: &Path, names: &[&str]| {
        std::fs::create_dir_all(to).unwrap();
        for name in names {
            std::fs::copy(ball.join(name), to.join(name)).unwrap();
        }
    };
    // Fewer than 3 lights.
    let two = d.join("two");
    copy_images(&two, &["led_0.png", "led_1.png"]);
    let e = failure_message(&[
        "calibrate",
        "lights",
        path(&two),
        "--out",
        path(&d.join("c.json")),
    ]);
    assert!(e.contains("at least 3 lights"), "{e}");
    // Inconsistent image sizes: the odd image is named.
    let three = d.join("three");
    copy_images(&three, &["led_0.png", "led_1.png", "led_2.png"]);
    let mixed = d.join("mixed");
    copy_images(&mixed, &["led_0.png", "led_1.png", "led_2.png"]);
    let small = d.join("small");
    microtexture_ok(&[
        "synth",
        "--width",
        "320",
        "--height",
        "240",
        "--chrome-ball-at-mm=0,0",
        "--out",
        path(&small),
    ]);
    std::fs::copy(small.join("led_3.png"), mixed.join("led_3.png")).unwrap();
    let e = failure_message(&[
        "calibrate",
        "lights",
        path(&mixed),
        "--out",
        path(&d.join("c.json")),
    ]);
    assert!(e.contains("led_3.png") && e.contains("one size"), "{e}");
    // Ring: a wrong ball diameter names the folder; different image sets name both; one place
    // twice cannot triangulate.
    let profile_out = d.join("p.json");
    let ring_failure = |second: &Path, diameter_mm: &str| {
        failure_message(&[
            "calibrate",
            "ring",
            path(&ball),
            path(second),
            "--ball-diameter-mm",
            diameter_mm,
            "--pixel-size-mm",
            "0.015",
            "--profile",
            path(&profile_out),
        ])
    };
    let e = ring_failure(&ball, "5");
    assert!(
        e.contains(path(&ball)) && e.contains("not the stated 5 mm"),
        "{e}"
    );
    let e = ring_failure(&three, "3");
    assert!(
        e.contains(path(&three)) && e.contains("same LED images"),
        "{e}"
    );
    let e = ring_failure(&ball, "3");
    assert!(e.contains("parallel"), "{e}");
    assert!(
        !profile_out.exists(),
        "a failed calibration wrote a profile"
    );

    // Flat: a white folder missing an image, and a profile fitted to another image size.
    let profile = d.join("profile.json");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ball.join("capture.json")).unwrap()).unwrap();
    manifest["format"] = "microtexture-profile/1".into();
    std::fs::write(&profile, manifest.to_string()).unwrap();
    let e = failure_message(&[
        "calibrate",
        "flat",
        path(&two),
        "--profile",
        path(&profile),
        "--in-place",
    ]);
    assert!(e.contains("two/led_") && e.contains("No such file"), "{e}");
    let white = d.join("white");
    microtexture_ok(&["synth", "--surface", "white-card", "--out", path(&white)]);
    microtexture_ok(&[
        "calibrate",
        "flat",
        path(&white),
        "--profile",
        path(&profile),
        "--degree",
        "3",
        "--in-place",
    ]);
    let e = failure_message(&[
        "reconstruct",
        path(&small),
        "--profile",
        path(&profile),
        "--out",
        path(&d.join("o")),
    ]);
    assert!(e.contains("flat_field") && e.contains("640×480"), "{e}");
    // A capture manifest is not a profile; a flat field for the wrong number of LEDs is named.
    let e = failure_message(&[
        "reconstruct",
        path(&white),
        "--profile",
        path(&white.join("capture.json")),
        "--out",
        path(&d.join("o")),
    ]);
    assert!(
        e.contains("microtexture-profile/1") && e.contains("format"),
        "{e}"
    );
    let mut broken: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&profile).unwrap()).unwrap();
    broken["flat_field"]["coefficients"]
        .as_array_mut()
        .unwrap()
        .pop();
    std::fs::write(&profile, broken.to_string()).unwrap();
    let e = failure_message(&[
        "reconstruct",
        path(&white),
        "--profile",
        path(&profile),
        "--out",
        path(&d.join("o")),
    ]);
    assert!(
        e.contains("flat_field.coefficients") && e.contains(path(&profile)),
        "{e}"
    );
    assert!(!d.join("o").exists());

    // Distant lights from one ball make a profile too, but only with a pixel size.
    let lights = d.join("lights.json");
    let calibration = d.join("lights-calibration.json");
    let base = [
        "calibrate",
        "lights",
        path(&ball),
        "--out",
        path(&calibration),
        "--profile",
        path(&lights),
    ];
    let e = failure_message(&base);
    assert!(e.contains("--pixel-size-mm"), "{e}");
    assert!(!calibration.exists() && !lights.exists());
    microtexture_ok(&[&base[..], &["--pixel-size-mm", "0.015"]].concat());
    microtexture_ok(&[
        "reconstruct",
        path(&white),
        "--profile",
        path(&lights),
        "--out",
        path(&d.join("o")),
        "--quiet",
    ]);
}

/// A device profile of the shipped sample's device (with a dark frame), and the folder whose
/// `ground_truth/` is the twill a simulated scan sees.
fn sample_device_profile(dir: &Path) -> (PathBuf, PathBuf) {
    let template = dir.join("template");
    microtexture_ok(&["synth", "--dark", "--out", path(&template)]);
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(template.join("capture.json")).unwrap())
            .unwrap();
    manifest["format"] = "microtexture-profile/1".into();
    let profile = dir.join("profile.json");
    std::fs::write(&profile, manifest.to_string()).unwrap();
    (profile, template)
}

#[test]
fn simulated_scan_through_the_cli_reconstructs_the_twill() {
    let dir = tempfile::tempdir().unwrap();
    let (profile, template) = sample_device_profile(dir.path());
    let (capture, out) = (dir.path().join("scan"), dir.path().join("out"));
    microtexture_ok(&[
        "scan",
        "--simulate",
        "twill",
        "--profile",
        path(&profile),
        "--out",
        path(&capture),
        "--reconstruct",
        path(&out),
        "--quiet",
    ]);
    let error = normal_error_deg(&out, &template);
    eprintln!("simulated scan → reconstruct: {error:.3}° mean normal error");
    assert!(error < 1.0, "{error:.3}°");
    // The scanned folder is a capture like any other.
    let again = dir.path().join("again");
    microtexture_ok(&[
        "reconstruct",
        path(&capture),
        "--out",
        path(&again),
        "--quiet",
    ]);
    assert!((normal_error_deg(&again, &template) - error).abs() < 1e-6);
}

/// Waits until `happened` holds, checking between polls that `child` still runs: the test
/// follows the run's own events (files it creates), never the clock. Panics naming `what` if
/// the run ends first.
fn wait_until(child: &mut std::process::Child, what: &str, happened: impl Fn() -> bool) {
    while !happened() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before {what}");
        }
        std::thread::yield_now();
    }
}

/// The files in the hidden staging folders of `dir` (what a run has written but not committed).
fn staged_files(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(".staging-"))
        .flat_map(|e| std::fs::read_dir(e.path()).into_iter().flatten().flatten())
        .map(|e| e.path())
        .filter(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.'))
        .collect()
}

#[test]
fn ctrl_c_stops_a_scan_with_the_leds_off_and_no_folder() {
    let dir = tempfile::tempdir().unwrap();
    let (profile, _) = sample_device_profile(dir.path());
    let capture = dir.path().join("scan");
    let mut child = Command::new(env!("CARGO_BIN_EXE_microtexture"))
        .args([
            "scan",
            "--simulate",
            "twill",
            "--profile",
            path(&profile),
            "--out",
            path(&capture),
            "--quiet",
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Interrupt it in the middle: once its first image is staged, with the others to come.
    wait_until(&mut child, "the first image was staged", || {
        !staged_files(&capture).is_empty()
    });
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let result = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("cancelled"), "{stderr}");
    assert!(
        !capture.exists(),
        "an interrupted scan left {}",
        capture.display()
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        2,
        "leftovers beside the scan"
    );
}

// ---------------------------------------------------------------------------------------------
// Safety (README: Safety): containment, budgets, one writer per folder, crash-consistent
// commits, what --force may touch.

/// The names of the hidden staging folders and journals in `dir`.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|entries| {
            entries
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with(".staging-") || n.starts_with(".microtexture"))
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn a_manifest_cannot_make_reconstruct_read_outside_its_folder() {
    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    edit_manifest(&capture, |m| m["ring"]["images"][2] = "../led_2.png".into());
    assert_fails_cleanly(&capture, &["capture.json", "ring.images[2]", "no folders"]);
    edit_manifest(&capture, |m| m["ring"]["images"][2] = "/etc/passwd".into());
    assert_fails_cleanly(&capture, &["ring.images[2]", "no folders"]);
    edit_manifest(&capture, |m| m["ring"]["images"][2] = "led_2.png".into());

    // A link inside the folder that points out of it.
    let outside = dir.path().join("elsewhere");
    std::fs::create_dir(&outside).unwrap();
    std::fs::rename(capture.join("led_2.png"), outside.join("led_2.png")).unwrap();
    std::os::unix::fs::symlink(outside.join("led_2.png"), capture.join("led_2.png")).unwrap();
    assert_fails_cleanly(
        &capture,
        &["led_2.png", "ring.images[2]", "outside the capture folder"],
    );
}

#[test]
fn devices_and_pipes_are_never_read_as_manifests_or_images() {
    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    std::fs::remove_file(capture.join("led_5.png")).unwrap();
    let fifo = Command::new("mkfifo")
        .arg(capture.join("led_5.png"))
        .status()
        .unwrap();
    assert!(fifo.success());
    // Whoever opens the FIFO to read it would block until a writer comes: a prober opens it for
    // writing without blocking, which succeeds only while a reader has it open (and then lets
    // that reader go on, to EOF), so a run that opened it is caught instead of hanging.
    let fifo_path = capture.join("led_5.png");
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let prober = {
        let done = done.clone();
        std::thread::spawn(move || {
            use std::os::unix::fs::OpenOptionsExt;
            /// `O_NONBLOCK` on Linux.
            const O_NONBLOCK: i32 = 0o4000;
            let mut opened = false;
            while !done.load(std::sync::atomic::Ordering::Acquire) {
                opened |= std::fs::OpenOptions::new()
                    .write(true)
                    .custom_flags(O_NONBLOCK)
                    .open(&fifo_path)
                    .is_ok();
                std::thread::yield_now();
            }
            opened
        })
    };
    assert_fails_cleanly(&capture, &["led_5.png", "not a regular file"]);
    done.store(true, std::sync::atomic::Ordering::Release);
    assert!(
        !prober.join().unwrap(),
        "the run opened the FIFO to read it"
    );

    let profile_out = dir.path().join("out");
    let stderr = failure_message(&[
        "reconstruct",
        path(&capture),
        "--profile",
        "/dev/zero",
        "--out",
        path(&profile_out),
        "--quiet",
    ]);
    assert!(
        stderr.contains("/dev/zero: is not a regular file"),
        "{stderr}"
    );
}

#[test]
fn duplicate_keys_and_byte_order_marks_get_their_own_message() {
    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    let file = capture.join("capture.json");
    let text = std::fs::read_to_string(&file).unwrap();
    std::fs::write(&file, format!("\u{feff}{text}")).unwrap();
    assert_fails_cleanly(&capture, &["capture.json", "byte-order mark"]);
    let duplicated = text.replacen(
        "\"encoding\"",
        "\"pixel_size_mm\": 0.02,\n  \"encoding\"",
        1,
    );
    std::fs::write(&file, duplicated).unwrap();
    assert_fails_cleanly(&capture, &["capture.json", "duplicate key `pixel_size_mm`"]);
}

#[test]
fn control_characters_from_a_manifest_are_escaped_when_printed() {
    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    // An unknown field is only warned about: its name reaches the terminal, escaped.
    edit_manifest(&capture, |m| m["\u{1b}[2Jwipe"] = 1.into());
    let out = dir.path().join("out");
    let result = microtexture(&["reconstruct", path(&capture), "--out", path(&out)]);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "{stderr}");
    assert!(
        !stderr.contains('\u{1b}'),
        "raw escape reached the terminal: {stderr:?}"
    );
    assert!(stderr.contains("\\u{1b}[2Jwipe"), "{stderr}");
    // A file name with one is refused by the validator, which quotes it as JSON.
    edit_manifest(&capture, |m| m["dark"] = "\u{1b}[31mred.png".into());
    let stderr = failure_message(&[
        "reconstruct",
        path(&capture),
        "--out",
        path(&out),
        "--force",
        "--quiet",
    ]);
    assert!(stderr.contains("field `dark`"), "{stderr}");
    assert!(!stderr.contains('\u{1b}'), "{stderr:?}");
}

/// The first `keep` bytes of a PNG: its signature and header chunk say its size, and the pixel
/// data are cut off, so decoding it fails.
fn truncate_png(path: &Path, keep: usize) {
    let bytes = std::fs::read(path).unwrap();
    std::fs::write(path, &bytes[..keep]).unwrap();
}

#[test]
fn the_decode_budget_refuses_a_capture_from_its_headers_before_decoding_any_image() {
    // Every image's pixel data cut off after its header: a run that decoded one before checking
    // the budget would report a damaged PNG, not the budget.
    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(capture.join("capture.json")).unwrap())
            .unwrap();
    for image in manifest["ring"]["images"].as_array().unwrap() {
        truncate_png(&capture.join(image.as_str().unwrap()), 64);
    }
    let out = dir.path().join("out");
    // 8 RGB images of 640×480: 7.0 MiB decoded.
    let result = microtexture(&[
        "reconstruct",
        path(&capture),
        "--out",
        path(&out),
        "--max-decode-mib",
        "5",
        "--quiet",
    ]);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(!result.status.success(), "{stderr}");
    assert!(
        stderr.contains("would decode to 8 MiB, more than the decode budget of 5 MiB")
            && stderr.contains("--max-decode-mib"),
        "{stderr}"
    );
    assert!(!out.exists());

    // One 8000² RGB PNG named by every light (1.4 GiB decoded), cut after its header, is
    // refused by the default budget.
    let huge = image::RgbImage::new(8000, 8000);
    huge.save(capture.join("huge.png")).unwrap();
    truncate_png(&capture.join("huge.png"), 64);
    edit_manifest(&capture, |m| {
        m["ring"]["images"] = serde_json::json!(vec!["huge.png"; 8]);
    });
    let result = microtexture(&[
        "reconstruct",
        path(&capture),
        "--out",
        path(&out),
        "--quiet",
    ]);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        stderr.contains("more than the decode budget of 1024 MiB"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn force_replaces_only_this_programs_files_and_never_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    let out = dir.path().join("out");
    std::fs::create_dir_all(out.join("mesh.obj")).unwrap();
    std::fs::write(out.join("mesh.obj/notes.txt"), "mine").unwrap();
    let result = microtexture(&[
        "reconstruct",
        path(&capture),
        "--out",
        path(&out),
        "--force",
        "--quiet",
    ]);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        !result.status.success() && stderr.contains("mesh.obj: is not a regular file"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("mesh.obj/notes.txt")).unwrap(),
        "mine"
    );
    assert!(
        !out.join("height.tiff").exists(),
        "refused before any output was written"
    );

    // Outputs into the capture folder may not replace its images.
    std::fs::rename(capture.join("led_3.png"), capture.join("height.png")).unwrap();
    edit_manifest(&capture, |m| m["ring"]["images"][3] = "height.png".into());
    let stderr = failure_message(&[
        "reconstruct",
        path(&capture),
        "--out",
        path(&capture),
        "--force",
        "--quiet",
    ]);
    assert!(stderr.contains("height.png: is an input"), "{stderr}");
    assert!(!capture.join("height.tiff").exists());
    assert!(leftovers(&capture).is_empty(), "{:?}", leftovers(&capture));
}

/// A 2592×1944 (5 MP) ring capture of the twill, rendered once per test binary.
fn five_megapixel_capture() -> &'static Path {
    static CAPTURE: std::sync::OnceLock<(tempfile::TempDir, PathBuf)> = std::sync::OnceLock::new();
    let (_, capture) = CAPTURE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let capture = dir.path().join("five");
        microtexture_ok(&[
            "synth",
            "--out",
            path(&capture),
            "--width",
            "2592",
            "--height",
            "1944",
        ]);
        (dir, capture)
    });
    capture
}

/// A reconstruction of the 5 MP capture into `out`, started and waited for until it has claimed
/// the folder.
fn reconstruction_claiming(out: &Path) -> std::process::Child {
    let mut child = Command::new(env!("CARGO_BIN_EXE_microtexture"))
        .args([
            "reconstruct",
            path(five_megapixel_capture()),
            "--out",
            path(out),
            "--quiet",
        ])
        .spawn()
        .unwrap();
    wait_until(&mut child, "it claimed its folder", || {
        out.join(".microtexture.lock").exists()
    });
    child
}

#[test]
fn a_second_run_into_the_same_folder_fails_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut first = reconstruction_claiming(&out);
    // The first run is stopped while it holds the folder: a second run that waited for the
    // folder instead of failing at once would never return.
    signal(&first, "STOP");
    let second = microtexture(&[
        "reconstruct",
        path(&twill_sample()),
        "--out",
        path(&out),
        "--force",
        "--quiet",
    ]);
    let stderr = String::from_utf8_lossy(&second.stderr);
    assert!(
        !second.status.success()
            && stderr.contains("another microtexture run is writing into this folder"),
        "{stderr}"
    );
    assert!(first.try_wait().unwrap().is_none(), "the first run ended");
    signal(&first, "CONT");
    assert!(first.wait().unwrap().success());
    assert!(
        out.join("report.json").exists() && leftovers(&out).is_empty(),
        "{:?}",
        leftovers(&out)
    );
}

fn signal(child: &std::process::Child, name: &str) {
    let kill = Command::new("kill")
        .args([&format!("-{name}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
}

#[test]
fn sigterm_during_a_reconstruction_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut child = reconstruction_claiming(&out);
    // In the middle of writing: once its first output is staged, stopped there and terminated.
    wait_until(&mut child, "its first output was staged", || {
        !staged_files(&out).is_empty()
    });
    signal(&child, "STOP");
    assert!(!staged_files(&out).is_empty());
    signal(&child, "TERM");
    signal(&child, "CONT");
    let status = child.wait_with_output().unwrap().status;
    assert_eq!(status.code(), Some(130));
    assert!(
        !out.exists() || std::fs::read_dir(&out).unwrap().next().is_none(),
        "left {:?}",
        std::fs::read_dir(&out).map(|d| d.map(|e| e.unwrap().file_name()).collect::<Vec<_>>())
    );
}

/// The bytes of each deterministic output in `dir` (report.json holds timings).
fn output_set(dir: &Path) -> Vec<(String, Option<Vec<u8>>)> {
    [
        "height.tiff",
        "normals.tiff",
        "normals.png",
        "albedo.png",
        "height.png",
        "confidence.tiff",
        "mesh.stl",
    ]
    .iter()
    .map(|name| (name.to_string(), std::fs::read(dir.join(name)).ok()))
    .collect()
}

#[test]
fn sigkill_at_any_instant_leaves_the_old_set_or_the_new_one_never_a_mix() {
    let dir = tempfile::tempdir().unwrap();
    let capture = five_megapixel_capture();
    let args = |out: &Path, new: bool| -> Vec<String> {
        let mut args: Vec<String> = [
            "reconstruct",
            path(capture),
            "--out",
            path(out),
            "--force",
            "--quiet",
            "--mesh-step",
            "2",
        ]
        .map(String::from)
        .to_vec();
        if new {
            args.push("--remove-plane".into());
        }
        args
    };
    let run = |out: &Path, new: bool| {
        let args = args(out, new);
        microtexture_ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    };
    let (old_dir, new_dir) = (dir.path().join("old"), dir.path().join("new"));
    run(&old_dir, false);
    let out = dir.path().join("out");
    let fill_with_old = || {
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir(&out).unwrap();
        for entry in std::fs::read_dir(&old_dir).unwrap() {
            let entry = entry.unwrap();
            std::fs::copy(entry.path(), out.join(entry.file_name())).unwrap();
        }
    };
    run(&new_dir, true);
    let (old, new) = (output_set(&old_dir), output_set(&new_dir));
    assert_ne!(old, new);
    // Kills at the run's own events, each stopped (SIGSTOP) where it was seen so that the kill
    // lands on the state the test inspected: once the folder is claimed, once outputs are
    // staged, and during the commit (its journal on disk). Before the journal the old set must
    // remain; from the journal on, the library's read completes the new one.
    let journal = out.join(microtexture::staging::JOURNAL_FILE);
    // What a kill at `event` left (after recovery), and whether the journal was on disk when
    // the run was stopped; `None` if the run ended before the event was seen.
    type Outputs = Vec<(String, Option<Vec<u8>>)>;
    let kill_at = |event: &str, happened: &dyn Fn() -> bool| -> Option<(Outputs, bool)> {
        fill_with_old();
        let mut child = Command::new(env!("CARGO_BIN_EXE_microtexture"))
            .args(args(&out, true))
            .spawn()
            .unwrap();
        // Spin without sleeping: the commit's journal lives for a few renames only.
        while !happened() {
            if child.try_wait().unwrap().is_some() {
                return None; // the run ended before the event was seen
            }
            std::hint::spin_loop();
        }
        signal(&child, "STOP");
        let journaled = journal.exists();
        signal(&child, "KILL");
        child.wait_with_output().unwrap();
        assert!(
            event == "commit" || !journaled,
            "{event}: the commit had begun"
        );
        // A read through the library completes an interrupted commit.
        microtexture::staging::recover(&out).unwrap();
        let seen = output_set(&out);
        // The next claim of the folder removes what the killed run staged.
        drop(microtexture::staging::Staging::new(&out, &[], true).unwrap());
        assert!(leftovers(&out).is_empty(), "{event}: {:?}", leftovers(&out));
        Some((seen, journaled))
    };
    let claimed = || out.join(".microtexture.lock").exists() && staged_files(&out).is_empty();
    let staged = || !staged_files(&out).is_empty() && !journal.exists();
    for (event, happened) in [
        ("claim", &claimed as &dyn Fn() -> bool),
        ("staged", &staged),
    ] {
        let (seen, _) = kill_at(event, happened).unwrap_or_else(|| panic!("{event} never seen"));
        assert!(seen == old, "killed at {event}: not the old set");
    }
    // The commit lasts a few renames, which a kill lands inside only now and then: each run
    // that is stopped with its journal on disk must leave the new set once recovered, and one
    // stopped just after it too. (The state a kill inside the commit leaves is built exactly by
    // `staging`'s unit test `a_commit_killed_midway_is_completed_by_the_next_reader`.)
    let mut commits = 0;
    for _ in 0..4 {
        if let Some((seen, journaled)) = kill_at("commit", &|| journal.exists()) {
            assert!(seen == new, "killed during the commit: not the new set");
            commits += usize::from(journaled);
        }
    }
    eprintln!("kills inside 4 commits: {commits}");
}

#[test]
fn calibrate_flat_refuses_clipped_or_non_uniform_targets_and_never_rewrites_unasked() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sample = twill_sample();
    let profile = d.join("profile.json");
    let mut manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(sample.join("capture.json")).unwrap())
            .unwrap();
    manifest["format"] = "microtexture-profile/1".into();
    std::fs::write(&profile, manifest.to_string()).unwrap();
    let before = std::fs::read(&profile).unwrap();
    let flat = |white: &Path| {
        failure_message(&[
            "calibrate",
            "flat",
            path(white),
            "--profile",
            path(&profile),
            "--in-place",
        ])
    };
    let clipped = d.join("clipped");
    microtexture_ok(&[
        "synth",
        "--surface",
        "white-card",
        "--ambient",
        "0.8",
        "--out",
        path(&clipped),
    ]);
    let e = flat(&clipped);
    assert!(
        e.contains("clipped/led_0.png") && e.contains("saturated"),
        "{e}"
    );
    // A patterned sample photographed instead of the card.
    let pattern = d.join("pattern");
    microtexture_ok(&["synth", "--surface", "jacquard", "--out", path(&pattern)]);
    let e = flat(&pattern);
    assert!(e.contains("not a uniform white target"), "{e}");
    assert_eq!(
        std::fs::read(&profile).unwrap(),
        before,
        "a refused fit changed the profile"
    );
    // Without --in-place or --out the profile is not touched.
    let white = d.join("white");
    microtexture_ok(&["synth", "--surface", "white-card", "--out", path(&white)]);
    let refused = microtexture(&[
        "calibrate",
        "flat",
        path(&white),
        "--profile",
        path(&profile),
    ]);
    let e = String::from_utf8_lossy(&refused.stderr);
    assert!(!refused.status.success() && e.contains("--out"), "{e}");
    assert_eq!(std::fs::read(&profile).unwrap(), before);
}

#[test]
#[ignore = "needs ../shared (see README: Test data)"]
fn eval_diligent_with_more_ring_lights_than_the_object_has_is_an_error() {
    let shared = microtexture_e2e::shared_data().expect("../shared");
    let ball = shared.join("data/diligent/ball");
    let e = failure_message(&["eval-diligent", path(&ball), "--ring-lights", "200"]);
    assert!(
        e.contains("200 asked for, but") && e.contains("96 lights"),
        "{e}"
    );
}

#[test]
fn physically_impossible_captures_are_refused_and_doubtful_pixels_lose_confidence() {
    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    // A dark frame brighter than every image: all light would be negative.
    image::RgbImage::from_pixel(640, 480, image::Rgb([255, 255, 255]))
        .save(capture.join("dark.png"))
        .unwrap();
    edit_manifest(&capture, |m| m["dark"] = "dark.png".into());
    assert_fails_cleanly(
        &capture,
        &["physically impossible", "darker than the dark frame"],
    );

    // Images clipped by ambient light: reconstructed, with a warning and lowered confidence.
    let bright = dir.path().join("bright");
    microtexture_ok(&["synth", "--ambient", "0.5", "--out", path(&bright)]);
    let out = dir.path().join("out");
    let result = microtexture_ok(&["reconstruct", path(&bright), "--out", path(&out), "--quiet"]);
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(
        stderr.contains("saturated in at least one image"),
        "{stderr}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let saturated = report["plausibility"]["saturated_percent"]
        .as_f64()
        .unwrap();
    assert!(saturated > 5.0, "{saturated}");
    let clean = dir.path().join("clean");
    microtexture_ok(&[
        "reconstruct",
        path(&twill_sample()),
        "--out",
        path(&clean),
        "--quiet",
    ]);
    let clean: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(clean.join("report.json")).unwrap()).unwrap();
    assert!(
        report["confidence_mean"].as_f64().unwrap()
            < clean["confidence_mean"].as_f64().unwrap() - 0.05,
        "{} vs {}",
        report["confidence_mean"],
        clean["confidence_mean"]
    );
}

#[test]
fn a_simulated_scan_with_each_shipped_profile_reconstructs_the_twill_within_half_a_degree() {
    let dir = tempfile::tempdir().unwrap();
    // The ground truth of the simulated camera's surface (the twill, seed 0).
    let truth = dir.path().join("truth");
    microtexture_ok(&["synth", "--out", path(&truth)]);
    for profile in ["ring", "calibrated", "two-rings"] {
        let profile_path = workspace().join(format!("samples/profiles/{profile}.json"));
        let (capture, out) = (
            dir.path().join(profile),
            dir.path().join(format!("{profile}-out")),
        );
        microtexture_ok(&[
            "scan",
            "--simulate",
            "twill",
            "--profile",
            path(&profile_path),
            "--out",
            path(&capture),
            "--reconstruct",
            path(&out),
            "--quiet",
        ]);
        let error = normal_error_deg(&out, &truth);
        eprintln!("simulated scan with samples/profiles/{profile}.json: {error:.3}°");
        assert!(error <= 0.5, "{profile}: {error:.3}°");
    }
}

#[test]
fn synth_force_replaces_the_whole_capture_and_calibrate_lights_follows_its_manifest() {
    let dir = tempfile::tempdir().unwrap();
    let capture = dir.path().join("capture");
    microtexture_ok(&["synth", "--dark", "--out", path(&capture)]);
    microtexture_ok(&["synth", "--count", "6", "--force", "--out", path(&capture)]);
    let mut names: Vec<String> = std::fs::read_dir(&capture)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "capture.json",
            "ground_truth",
            "led_0.png",
            "led_1.png",
            "led_2.png",
            "led_3.png",
            "led_4.png",
            "led_5.png"
        ],
        "stale images of the earlier capture are left"
    );
    // A chrome-ball folder with a capture.json is calibrated from the images it names, not from
    // whatever else the folder holds.
    let ball = dir.path().join("ball");
    microtexture_ok(&["synth", "--chrome-ball-at-mm", "0,0", "--out", path(&ball)]);
    std::fs::copy(ball.join("led_0.png"), ball.join("led_9.png")).unwrap();
    let calibration = dir.path().join("calibration.json");
    microtexture_ok(&[
        "calibrate",
        "lights",
        path(&ball),
        "--out",
        path(&calibration),
    ]);
    let calibration: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&calibration).unwrap()).unwrap();
    let images: Vec<&str> = calibration["lights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["image"].as_str().unwrap())
        .collect();
    assert_eq!(
        images,
        (0..8).map(|k| format!("led_{k}.png")).collect::<Vec<_>>()
    );
}

#[test]
fn a_scan_whose_size_does_not_fit_the_profiles_flat_field_fails_before_the_first_led() {
    let dir = tempfile::tempdir().unwrap();
    let (capture, out) = (dir.path().join("scan"), dir.path().join("out"));
    let calibrated = workspace().join("samples/profiles/calibrated.json");
    let e = failure_message(&[
        "scan",
        "--simulate",
        "twill",
        "--simulate-size",
        "320x240",
        "--profile",
        path(&calibrated),
        "--out",
        path(&capture),
        "--reconstruct",
        path(&out),
        "--quiet",
    ]);
    assert!(
        e.contains("320×240") && e.contains("flat field is fitted to 640×480"),
        "{e}"
    );
    assert!(
        !capture.exists() && !out.exists(),
        "a failed scan left a folder"
    );
}

/// The shipped sample reconstructed into `dir/twill`.
fn reconstructed_sample(dir: &Path) -> PathBuf {
    let reconstruction = dir.join("twill");
    microtexture_ok(&[
        "reconstruct",
        path(&twill_sample()),
        "--out",
        path(&reconstruction),
        "--quiet",
    ]);
    reconstruction
}

#[test]
fn analyze_reads_a_reconstruction_a_capture_and_a_height_tiff_alike() {
    let dir = tempfile::tempdir().unwrap();
    let reconstruction = reconstructed_sample(dir.path());
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(reconstruction.join("report.json")).unwrap())
            .unwrap();
    assert_eq!(report["analysis"]["format"], "microtexture-analysis/1");
    let read = |out: &Path| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(out.join("analysis.json")).unwrap()).unwrap()
    };
    let (from_folder, from_capture, from_tiff) = (
        dir.path().join("a"),
        dir.path().join("b"),
        dir.path().join("c"),
    );
    microtexture_ok(&[
        "analyze",
        path(&reconstruction),
        "--out",
        path(&from_folder),
        "--quiet",
    ]);
    microtexture_ok(&[
        "analyze",
        path(&twill_sample()),
        "--out",
        path(&from_capture),
        "--quiet",
    ]);
    // The report states the waveband its heights are trusted in; analyze filters to it by
    // default, and the same numbers given explicitly to the height TIFF give the same analysis.
    let band = &report["instrument_limits"]["waveband"];
    let (short, long) = (
        band["short_mm"].as_f64().unwrap(),
        band["long_mm"].as_f64().unwrap(),
    );
    let tiff = reconstruction.join("height.tiff");
    let (short_arg, long_arg) = (short.to_string(), long.to_string());
    microtexture_ok(&[
        "analyze",
        path(&tiff),
        "--pixel-size-mm",
        "0.015",
        "--s-filter-mm",
        &short_arg,
        "--l-filter-mm",
        &long_arg,
        "--out",
        path(&from_tiff),
        "--quiet",
    ]);
    let full = dir.path().join("d");
    microtexture_ok(&[
        "analyze",
        path(&reconstruction),
        "--full-band",
        "--out",
        path(&full),
        "--quiet",
    ]);
    let (a, b, c, d) = (
        read(&from_folder),
        read(&from_capture),
        read(&from_tiff),
        read(&full),
    );
    // The same height field three ways: the same parameters; report.json holds the
    // full-band analysis, the same as analyze's with --full-band.
    assert_eq!(a["parameters"], b["parameters"]);
    assert_eq!(a["parameters"], c["parameters"]);
    assert_eq!(d["parameters"], report["analysis"]["parameters"]);
    assert!(a["statistics"]["albedo_grey"].is_object() && c["statistics"]["albedo_grey"].is_null());
    assert_eq!(a["filters"]["F"]["operator"], "plane");
    assert_eq!(a["filters"]["S"]["nesting_index_mm"].as_f64(), Some(short));
    assert_eq!(a["filters"]["L"]["nesting_index_mm"].as_f64(), Some(long));
    assert!(a["filters"]["note"]
        .as_str()
        .unwrap()
        .contains("trusted waveband"));
    assert!(d["filters"]["S"].is_null() && d["filters"]["L"].is_null());
    // The model's waveband at 0.015 mm over 640 × 480: 0.05 mm (2.7 px) to 1 mm (a fifth of
    // 7.2 mm, rounded down to the preferred series).
    assert_eq!((short, long), (0.05, 1.0));
    assert_eq!(report["instrument_limits"]["source"], "model");
    let noise = report["instrument_limits"]["measurement_noise_um"]
        .as_f64()
        .unwrap();
    assert!(noise > 0.0 && noise < 1.0, "{noise} µm");
    // The twill's yarn pitch is 0.5 mm.
    let period = a["spectrum"]["summary"]["dominant_period_mm"]
        .as_f64()
        .unwrap();
    assert!((period - 0.5).abs() < 0.015, "{period}");
}

#[test]
fn analyze_writes_plots_and_the_haptic_card_and_force_without_plots_removes_the_old_ones() {
    let dir = tempfile::tempdir().unwrap();
    let reconstruction = reconstructed_sample(dir.path());
    let out = dir.path().join("analysis");
    let plots = [
        "histograms.png",
        "abbott_firestone.png",
        "radial_psd.png",
        "psd.png",
        "fft_magnitude.png",
        "haptic.png",
    ];
    microtexture_ok(&[
        "analyze",
        path(&reconstruction),
        "--out",
        path(&out),
        "--speed-mm-s",
        "50",
        "--direction-deg",
        "-30",
        "--quiet",
    ]);
    for file in plots {
        let image = image::open(out.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert!(image.width() >= 400 && image.height() >= 300, "{file}");
    }
    let haptic: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("haptic.json")).unwrap()).unwrap();
    assert_eq!(haptic["format"], "microtexture-haptic/1");
    assert_eq!(haptic["sliding"]["speed_mm_s"], 50.0);
    assert_eq!(haptic["sliding"]["direction_deg"], -30.0);
    // The twill's weave period 0.5 mm at 50 mm/s: vibration around 100 Hz (along −30°, the yarns
    // cross the path at other periods too, so only the order of magnitude is checked here).
    let peak = haptic["vibration"]["peak_frequency_hz"].as_f64().unwrap();
    assert!((20.0..500.0).contains(&peak), "{peak} Hz");
    // Again into the same folder: refused without --force; with it and --no-plots, the folder
    // holds the new analysis and no plot of the old one.
    let again = [
        "analyze",
        path(&reconstruction),
        "--out",
        path(&out),
        "--no-plots",
        "--quiet",
    ];
    let refused = microtexture(&again);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("already exists"));
    let mut forced = again.to_vec();
    forced.push("--force");
    microtexture_ok(&forced);
    for file in plots {
        assert!(
            !out.join(file).exists(),
            "{file} of the earlier run is still there"
        );
    }
    assert!(out.join("analysis.json").is_file() && out.join("haptic.json").is_file());
}

#[test]
fn analyze_errors_name_the_option() {
    let dir = tempfile::tempdir().unwrap();
    let reconstruction = reconstructed_sample(dir.path());
    let out = dir.path().join("out");
    let tiff = reconstruction.join("height.tiff");
    let folder = path(&reconstruction);
    for (args, expected) in [
        (vec![folder, "--form", "poly:11"], "--form"),
        (vec![folder, "--s-filter-mm", "0.01"], "--s-filter-mm"),
        (vec![folder, "--l-filter-mm=-1"], "--l-filter-mm"),
        (
            vec![folder, "--s-filter-mm", "1e12"],
            "longer than the field",
        ),
        (
            vec![folder, "--s-filter-mm", "0.5", "--l-filter-mm", "0.2"],
            "--l-filter-mm",
        ),
        (
            vec![folder, "--iso-nesting", "--s-filter-mm", "0.1"],
            "iso_nesting",
        ),
        (vec![folder, "--pixel-size-mm", "0.01"], "--pixel-size-mm"),
        (vec![path(&tiff)], "--pixel-size-mm"),
        (vec![path(&tiff), "--pixel-size-mm", "0"], "--pixel-size-mm"),
        (vec![path(dir.path())], "neither a reconstruction folder"),
        (vec![folder, "--speed-mm-s", "0"], "speed_mm_s"),
        (vec![folder, "--direction-deg", "inf"], "direction_deg"),
    ] {
        let mut all = vec!["analyze"];
        all.extend(&args);
        all.extend(["--out", path(&out)]);
        let result = microtexture(&all);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert!(
            !result.status.success() && !stderr.contains("panicked"),
            "{args:?}: {stderr}"
        );
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} left an output");
    }
}

#[test]
fn option_values_a_command_would_refuse_are_refused_naming_the_option() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let sample = twill_sample();
    let cases: [(&[&str], &str); 4] = [
        (
            &[
                "reconstruct",
                path(&sample),
                "--out",
                path(&out),
                "--mesh-step",
                "0",
            ],
            "--mesh-step",
        ),
        (
            &[
                "reconstruct",
                path(&sample),
                "--out",
                path(&out),
                "--meshes",
                "obj,fbx",
            ],
            "--meshes",
        ),
        (&["synth", "--out", path(&out), "--count", "2"], "--count"),
        (
            &[
                "synth",
                "--out",
                path(&out),
                "--lights",
                "distant",
                "--elevation-deg",
                "95",
            ],
            "--elevation-deg",
        ),
    ];
    for (args, option) in cases {
        let result = microtexture(args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert!(
            !result.status.success() && stderr.contains(option),
            "{args:?}: {stderr}"
        );
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    // Listing devices opens no serial port unless asked to.
    let listed = microtexture_ok(&["devices"]);
    assert!(String::from_utf8_lossy(&listed.stdout).contains("not opened; --probe"));
}

#[test]
fn a_flat_field_with_zero_or_negative_gains_is_refused_where_it_enters() {
    let dir = tempfile::tempdir().unwrap();
    let capture = sample_copy(dir.path());
    for gain in [0.0, -1.0] {
        edit_manifest(&capture, |m| {
            m["flat_field"] = serde_json::json!({
                "format": "microtexture-flatfield/1", "degree": 0, "width": 640, "height": 480,
                "coefficients": vec![vec![gain]; 8],
            });
        });
        assert_fails_cleanly(
            &capture,
            &["flat_field", "the gain of light 0 at pixel (0, 0)"],
        );
    }
}

#[test]
fn a_profile_cannot_make_a_scan_write_outside_its_folder() {
    let dir = tempfile::tempdir().unwrap();
    let mut profile: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(workspace().join("samples/profiles/ring.json")).unwrap(),
    )
    .unwrap();
    profile["ring"]["images"][1] = "../escape.png".into();
    let profile_path = dir.path().join("profile.json");
    std::fs::write(&profile_path, profile.to_string()).unwrap();
    let capture = dir.path().join("scans/one");
    let e = failure_message(&[
        "scan",
        "--simulate",
        "twill",
        "--profile",
        path(&profile_path),
        "--out",
        path(&capture),
        "--quiet",
    ]);
    assert!(
        e.contains("profile.json") && e.contains("ring.images[1]"),
        "{e}"
    );
    assert!(!dir.path().join("scans/escape.png").exists() && !capture.exists());
}

#[test]
fn remix_commands_write_texture_folders_that_read_back_and_name_bad_options() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scan = d.join("scan");
    microtexture_ok(&[
        "reconstruct",
        path(&twill_sample()),
        "--out",
        path(&scan),
        "--quiet",
    ]);
    let read_report = |folder: &Path| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(folder.join("report.json")).unwrap()).unwrap()
    };
    let grown = d.join("grown");
    microtexture_ok(&[
        "remix",
        "grow",
        path(&scan),
        "--size-mm",
        "12x6",
        "--method",
        "random-phase",
        "--seed",
        "7",
        "--out",
        path(&grown),
        "--quiet",
    ]);
    let report = read_report(&grown);
    // 12 × 6 mm at the sample's 0.015 mm/px.
    assert_eq!(
        (report["width"].as_u64(), report["height"].as_u64()),
        (Some(800), Some(400))
    );
    assert_eq!(report["provenance"]["parameters"]["method"], "random-phase");
    assert_eq!(report["provenance"]["parameters"]["seed"], 7);
    assert!(report["provenance"]["sources"][0]
        .as_str()
        .unwrap()
        .ends_with("scan"));
    // A remix folder is a source like a scan: match it to Sq = 4 µm, and the report's own
    // analysis says so.
    let matched = d.join("matched");
    microtexture_ok(&[
        "remix",
        "match",
        path(&grown),
        "--sq-um",
        "4",
        "--out",
        path(&matched),
        "--quiet",
    ]);
    let sq = read_report(&matched)["analysis"]["parameters"]["Sq_um"]
        .as_f64()
        .unwrap();
    assert!((sq - 4.0).abs() < 0.08, "Sq {sq} µm");
    // Errors name the option; nothing is written.
    for (args, expected) in [
        (
            vec![
                "grow",
                path(&scan),
                "--size-mm",
                "0.05x6",
                "--method",
                "quilting",
            ],
            "--size-mm",
        ),
        (
            vec!["match", path(&scan), "--ssk", "3", "--sku", "2"],
            "--sku",
        ),
        (
            vec!["blend", path(&scan), path(&grown), "--t", "1.5"],
            "--t",
        ),
    ] {
        let bad = d.join("bad");
        let mut full = vec!["remix"];
        full.extend(args);
        full.extend(["--out", path(&bad)]);
        let message = failure_message(&full);
        assert!(message.contains(expected), "{full:?}: {message}");
        assert!(!bad.exists(), "{full:?} left {}", bad.display());
    }
}

/// A reconstruction folder `dir/name` (without meshes) of a capture `synth` renders with
/// `options` into `dir/name-capture`.
fn synth_scan(dir: &Path, name: &str, options: &[&str]) -> PathBuf {
    let capture = dir.join(format!("{name}-capture"));
    let out = dir.join(name);
    let mut args = vec!["synth", "--out", path(&capture)];
    args.extend(options);
    microtexture_ok(&args);
    microtexture_ok(&[
        "reconstruct",
        path(&capture),
        "--out",
        path(&out),
        "--quiet",
        "--meshes",
        "none",
    ]);
    out
}

/// `microtexture library`: scans added, a search whose JSON names each match's material,
/// distance and reasons, a CSV export with one row per record, and wrong inputs refused naming
/// the file or option.
#[test]
fn library_commands_add_search_export_and_refuse_wrong_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let scan = |surface: &str, seed: &str| {
        synth_scan(
            dir.path(),
            &format!("{surface}-{seed}"),
            &[
                "--surface",
                surface,
                "--seed",
                seed,
                "--width",
                "240",
                "--height",
                "180",
            ],
        )
    };
    let (twill, sand, other_sand) = (
        scan("twill", "1"),
        scan("sandpaper", "1"),
        scan("sandpaper", "2"),
    );
    let db = dir.path().join("swatches.mtlib");
    microtexture_ok(&["library", "init", path(&db)]);
    microtexture_ok(&[
        "library",
        "add",
        path(&db),
        path(&twill),
        "--material",
        "twill",
        "--tag",
        "woven",
    ]);
    microtexture_ok(&[
        "library",
        "add",
        path(&db),
        path(&sand),
        "--material",
        "sandpaper",
        "--name",
        "P120",
        "--sample",
        "S1",
        "--date",
        "2026-03-01",
    ]);
    let found = microtexture_ok(&[
        "library",
        "search",
        path(&db),
        "--like",
        path(&other_sand),
        "--k",
        "2",
        "--json",
    ]);
    let found: serde_json::Value = serde_json::from_slice(&found.stdout).unwrap();
    let found = found.as_array().unwrap();
    assert_eq!(found.len(), 2);
    assert_eq!(
        (found[0]["name"].as_str(), found[0]["material"].as_str()),
        (Some("P120"), Some("sandpaper"))
    );
    assert!(found[0]["distance"].as_f64().unwrap() < found[1]["distance"].as_f64().unwrap());
    assert!(found[0]["reasons"]
        .as_array()
        .unwrap()
        .iter()
        .all(|r| r.is_string()));
    let csv = dir.path().join("swatches.csv");
    microtexture_ok(&["library", "export", path(&db), "--csv", path(&csv)]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(lines[0].starts_with("name,material,tags,sample,date") && lines[0].contains(",Sq_um,"));
    let columns = lines[0].split(',').count();
    assert!(
        lines[1..].iter().all(|l| l.split(',').count() == columns),
        "{text}"
    );

    let refused = |args: &[&str], expected: &[&str]| {
        let result = microtexture(args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(1), "{args:?}: {stderr}");
        for e in expected {
            assert!(stderr.contains(e), "{args:?}: {stderr} lacks {e}");
        }
        assert!(!stderr.contains("panicked"), "{stderr}");
    };
    refused(
        &[
            "library",
            "add",
            path(&db),
            path(&sand),
            "--material",
            "sandpaper",
        ],
        &["swatches.mtlib", "record `P120`"],
    );
    refused(
        &[
            "library",
            "add",
            path(&db),
            path(&other_sand),
            "--material",
            "sandpaper",
            "--sample",
            "S1",
            "--date",
            "2026-02-30",
        ],
        &["date", "2026-02-30", "YYYY-MM-DD"],
    );
    refused(
        &[
            "library",
            "search",
            path(&db),
            "--like",
            path(&twill),
            "--k",
            "0",
        ],
        &["--k"],
    );
    refused(
        &["library", "show", path(&db), "P80"],
        &["no record named `P80`"],
    );
    refused(
        &["library", "init", path(&db)],
        &["swatches.mtlib", "exists already"],
    );
    refused(
        &["library", "export", path(&db), "--csv", path(&csv)],
        &["swatches.csv", "already exists"],
    );
    refused(
        &["library", "list", path(&twill.join("report.json"))],
        &["report.json", "not a SQLite database"],
    );
    let cut = dir.path().join("cut.mtlib");
    std::fs::copy(&db, &cut).unwrap();
    let length = std::fs::metadata(&cut).unwrap().len();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&cut)
        .unwrap()
        .set_len(length / 2)
        .unwrap();
    refused(
        &["library", "list", path(&cut)],
        &["cut.mtlib", "truncated"],
    );
}

#[test]
fn print_writes_a_closed_stl_in_the_folder_named_and_names_every_bad_option() {
    let dir = tempfile::tempdir().unwrap();
    let texture = dir.path().join("twill");
    microtexture_ok(&[
        "reconstruct",
        path(&twill_sample()),
        "--out",
        path(&texture),
        "--outputs",
        "maps",
        "--quiet",
    ]);
    let solids = dir.path().join("solids");
    let stl = solids.join("twill.stl");
    microtexture_ok(&[
        "print",
        path(&texture),
        "--scale",
        "5",
        "--base-mm",
        "2",
        "--out",
        path(&stl),
        "--report",
        path(&solids.join("twill.json")),
        "--quiet",
    ]);
    // Binary STL, read by its specification: 80-byte header, count, 50 bytes per triangle;
    // closed: every undirected edge in exactly two triangles.
    let bytes = std::fs::read(&stl).unwrap();
    let count = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert_eq!(bytes.len(), 84 + 50 * count);
    let vertex = |t: usize, v: usize| -> [u32; 3] {
        let at = 84 + 50 * t + 12 + 12 * v;
        std::array::from_fn(|k| {
            u32::from_le_bytes(bytes[at + 4 * k..at + 4 * k + 4].try_into().unwrap())
        })
    };
    let mut edges = std::collections::HashMap::<_, usize>::new();
    for t in 0..count {
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            let (p, q) = (vertex(t, a), vertex(t, b));
            *edges
                .entry(if p < q { (p, q) } else { (q, p) })
                .or_default() += 1;
        }
    }
    assert!(
        edges.values().all(|&n| n == 2),
        "an edge is not shared by exactly two triangles"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(solids.join("twill.json")).unwrap()).unwrap();
    assert!(report.is_object());
    assert_eq!(
        std::fs::read_dir(&solids).unwrap().count(),
        2,
        "only the solid and its report"
    );

    let refused = dir.path().join("refused");
    let cases: [(&[&str], &[&str]); 6] = [
        (&["--scale", "0"], &["--scale", "0"]),
        (&["--base-mm", "-1"], &["--base-mm", "-1 mm"]),
        (
            &["--relief-exaggeration", "nan"],
            &["--relief-exaggeration"],
        ),
        (&["--nozzle-mm", "-0.4"], &["--nozzle-mm"]),
        (&["--mesh-error-um", "-2"], &["--mesh-error-um"]),
        (
            &["--mesh-max-triangles", "1"],
            &["--mesh-max-triangles", "at least 2"],
        ),
    ];
    for (extra, expected) in cases {
        let solid = refused.join("solid.3mf");
        let mut args = vec!["print", path(&texture), "--out", path(&solid)];
        args.extend(extra);
        let message = failure_message(&args);
        for text in expected {
            assert!(
                message.contains(text),
                "{extra:?}: {text} not in: {message}"
            );
        }
    }
    let message = failure_message(&[
        "print",
        path(&texture),
        "--out",
        path(&refused.join("solid.obj")),
    ]);
    assert!(
        message.contains("solid.obj") && message.contains(".3mf or .stl"),
        "{message}"
    );
    let message = failure_message(&[
        "print",
        path(&texture),
        "--out",
        path(&refused.join("solid.stl")),
        "--report",
        path(&dir.path().join("elsewhere/report.json")),
    ]);
    assert!(
        message.contains("must be in the folder of the solid"),
        "{message}"
    );
    // An existing solid is kept unless --force.
    let message = failure_message(&["print", path(&texture), "--out", path(&stl)]);
    assert!(message.contains("twill.stl"), "{message}");
    assert_eq!(std::fs::read(&stl).unwrap(), bytes);
    assert!(!refused.exists(), "a refused print left {refused:?}");
}

/// `microtexture library compare` and `library trend`: a scan of a sample moved on the stage
/// compared with the first by record name and by folder, every output written; the trend of
/// the sample's two dates; an unknown record, scans of different pixel sizes and an unknown
/// sample refused naming them, with nothing written.
#[test]
fn library_compare_and_trend_write_their_outputs_and_refuse_wrong_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let scan = |name: &str, extra: &[&str]| {
        let mut options = vec![
            "--surface",
            "sandpaper",
            "--width",
            "200",
            "--height",
            "150",
        ];
        options.extend(extra);
        synth_scan(dir.path(), name, &options)
    };
    let before = scan("before", &[]);
    let after = scan(
        "after",
        &["--move-mm", "-0.06,0.021", "--dent-at-mm", "0.4,0.2"],
    );
    let coarse = scan("coarse", &["--pixel-size-mm", "0.02"]);
    let db = dir.path().join("ageing.mtlib");
    microtexture_ok(&["library", "init", path(&db)]);
    for (folder, date) in [(&before, "2026-03-01"), (&after, "2026-04-12")] {
        microtexture_ok(&[
            "library",
            "add",
            path(&db),
            path(folder),
            "--material",
            "bioplastic",
            "--sample",
            "B7",
            "--date",
            date,
        ]);
    }
    let out = dir.path().join("compared");
    microtexture_ok(&[
        "library",
        "compare",
        path(&db),
        "before",
        path(&after),
        "--out",
        path(&out),
    ]);
    for file in ["difference.tiff", "difference.png", "compare.json"] {
        assert!(out.join(file).is_file(), "{file}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap()).unwrap();
    assert_eq!(json["format"], "microtexture-compare/1");
    assert_eq!(json["a"]["record"], "before");
    assert!(json["b"]["record"].is_null(), "B was given as a folder");
    let shift = json["shift_mm"].as_array().unwrap();
    assert!(
        (shift[0].as_f64().unwrap() + 0.06).abs() < 0.001,
        "{shift:?}"
    );
    assert!(
        (shift[1].as_f64().unwrap() - 0.021).abs() < 0.001,
        "{shift:?}"
    );
    assert!(json["parameters"]["Sa_um"]["relative_change"].is_number());
    let checked = microtexture_ok(&["library", "check", path(&db)]);
    assert!(String::from_utf8_lossy(&checked.stderr)
        .contains("2 records, every page and every record intact"));
    let trend = dir.path().join("trend");
    microtexture_ok(&[
        "library",
        "trend",
        path(&db),
        "--sample",
        "B7",
        "--out",
        path(&trend),
    ]);
    let csv = std::fs::read_to_string(trend.join("trend.csv")).unwrap();
    let dates: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap())
        .collect();
    assert_eq!(dates, ["2026-03-01", "2026-04-12"], "{csv}");
    let plot = image::open(trend.join("trend.png")).unwrap();
    assert!(plot.width() > 1000 && plot.height() > 500);

    let refused = |args: &[&str], expected: &[&str], unwritten: &Path| {
        let result = microtexture(args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert_eq!(result.status.code(), Some(1), "{args:?}: {stderr}");
        for e in expected {
            assert!(stderr.contains(e), "{args:?}: {stderr} lacks {e}");
        }
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(
            !unwritten.exists(),
            "{args:?} wrote {}",
            unwritten.display()
        );
    };
    let bad = dir.path().join("bad");
    refused(
        &[
            "library",
            "compare",
            path(&db),
            "before",
            "week 9",
            "--out",
            path(&bad),
        ],
        &["ageing.mtlib", "`week 9`"],
        &bad,
    );
    refused(
        &[
            "library",
            "compare",
            path(&db),
            "before",
            path(&coarse),
            "--out",
            path(&bad),
        ],
        &["pixel sizes", "0.015 mm", "0.02 mm"],
        &bad,
    );
    refused(
        &[
            "library",
            "trend",
            path(&db),
            "--sample",
            "B8",
            "--out",
            path(&bad),
        ],
        &["`B8`", "B7"],
        &bad,
    );
    refused(
        &[
            "library",
            "compare",
            path(&db),
            "before",
            "after",
            "--out",
            path(&out),
        ],
        &["already exists"],
        &dir.path().join("never"),
    );
}

/// `reconstruct` of the shipped sample into `out` writing height.tiff alone, with `extra`
/// options; its report.json.
fn reconstruct_height(out: &Path, extra: &[&str]) -> serde_json::Value {
    let sample = twill_sample();
    let mut args = vec![
        "reconstruct",
        path(&sample),
        "--out",
        path(out),
        "--outputs",
        "height.tiff",
        "--quiet",
    ];
    args.extend(extra);
    microtexture_ok(&args);
    serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap()
}

#[test]
fn reconstruct_form_and_l_filter_are_reported_and_bad_values_name_the_option() {
    let dir = tempfile::tempdir().unwrap();
    let report = reconstruct_height(
        &dir.path().join("out"),
        &["--form", "poly:2", "--l-filter-mm", "2"],
    );
    let filters = &report["height_filters"];
    assert_eq!(filters["F"]["operator"], "poly:2", "{filters}");
    assert_eq!(filters["L"]["nesting_index_mm"], 2.0, "{filters}");
    assert_eq!(
        filters["L"]["transmission_at_nesting_index"], 0.5,
        "{filters}"
    );
    assert!(filters["S"].is_null(), "{filters}");
    assert_eq!(report["plane_removed"], true);
    assert_eq!(report["provenance"]["parameters"]["form"], "poly:2");
    // The default stores the height as integrated, with no form or filter.
    let report = reconstruct_height(&dir.path().join("default"), &[]);
    assert_eq!(report["height_filters"]["F"]["operator"], "none");
    assert!(report["height_filters"]["L"].is_null());
    assert_eq!(report["plane_removed"], false);

    let sample = twill_sample();
    let fails = |extra: &[&str], expected: &[&str]| {
        let bad = dir.path().join("bad");
        let mut args = vec!["reconstruct", path(&sample), "--out", path(&bad), "--quiet"];
        args.extend(extra);
        let result = microtexture(&args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        // 2: refused by the command line's parser; 1: by the library.
        assert!(
            matches!(result.status.code(), Some(1 | 2)),
            "{extra:?}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{extra:?}: {stderr}");
        for text in expected {
            assert!(stderr.contains(text), "{extra:?}: {stderr}");
        }
        assert!(!bad.exists(), "{extra:?} left {}", bad.display());
    };
    fails(&["--form", "cubic"], &["--form", "cubic", "poly:N"]);
    fails(&["--form", "poly:11"], &["--form", "poly:11"]);
    fails(&["--l-filter-mm", "0.02"], &["--l-filter-mm", "two pixels"]);
    fails(&["--l-filter-mm", "-1"], &["--l-filter-mm", "> 0"]);
    fails(
        &["--remove-plane", "--form", "poly:2"],
        &["--remove-plane", "--form"],
    );
}

#[test]
#[ignore = "needs python3 with numpy and scipy (see README: Test data)"]
fn reconstruct_levels_the_height_as_numpy_and_scipy_do() {
    // Independent oracle: numpy's least-squares plane and scipy.ndimage.gaussian_filter with the
    // ISO 16610-61 σ = λc/π·√(ln 2/2), reflect edges, truncated at 4σ — applied to the height of a
    // default run — against the height `--form plane --l-filter-mm 1` stored.
    let python =
        python_with_scipy().expect("python3 with numpy and scipy (pip install numpy scipy)");
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        reconstruct_height(&out, extra);
        microtexture::formats::maps::read_tiff_grid(&out.join("height.tiff")).unwrap()
    };
    let raw: microtexture::Grid<f32> = run("raw", &[]);
    let levelled: microtexture::Grid<f32> =
        run("levelled", &["--form", "plane", "--l-filter-mm", "1"]);
    let (w, h) = (raw.width(), raw.height());
    let input = dir.path().join("raw.f64");
    let output = dir.path().join("levelled.f64");
    let bytes: Vec<u8> = raw
        .as_slice()
        .iter()
        .flat_map(|&v| (v as f64).to_le_bytes())
        .collect();
    std::fs::write(&input, bytes).unwrap();
    let script = "import sys, numpy as np, scipy.ndimage as nd\n\
                  w, h, px, lc = int(sys.argv[3]), int(sys.argv[4]), 0.015, 1.0\n\
                  z = np.fromfile(sys.argv[1], '<f8').reshape(h, w)\n\
                  r, c = np.mgrid[0:h, 0:w]\n\
                  a = np.stack([np.ones(z.size), c.ravel() * px, -r.ravel() * px], 1)\n\
                  z = z - (a @ np.linalg.lstsq(a, z.ravel(), rcond=None)[0]).reshape(h, w)\n\
                  s = lc / np.pi * np.sqrt(np.log(2) / 2) / px\n\
                  (z - nd.gaussian_filter(z, s, mode='reflect', truncate=4.0)).astype('<f8').tofile(sys.argv[2])\n";
    let result = Command::new(python)
        .args(["-c", script])
        .args([path(&input), path(&output), &w.to_string(), &h.to_string()])
        .output()
        .unwrap();
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let theirs: Vec<f64> = std::fs::read(&output)
        .unwrap()
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    let worst = levelled
        .as_slice()
        .iter()
        .zip(&theirs)
        .fold(0.0f64, |m, (a, b)| m.max((*a as f64 - b).abs()));
    let range = theirs.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    eprintln!("largest difference to numpy/scipy: {worst:.2e} mm of heights up to {range:.2e} mm");
    assert!(range > 1e-3, "the filtered sample has relief: {range} mm");
    assert!(worst < 1e-6, "{worst} mm");
}

#[test]
fn calibrate_ring_on_a_two_ring_device_takes_each_folders_own_mask_of_the_ball() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (w, h, pixel) = (640usize, 480usize, 0.015);
    // Rendered chrome balls under 16 uneven LEDs (±20 % gains, a cosine lobe, 20 % vignetting):
    // the drawn ring and a lower, wider one, half a step round, whose light on the twill around
    // the ball hides the ball's silhouette.
    let places = [[-2.6, 1.5], [2.6, -1.5], [2.6, 1.5], [-2.6, -1.5]];
    let balls: Vec<PathBuf> = (0..places.len())
        .map(|i| d.join(format!("ball_{i}")))
        .collect();
    for (ball, [x, y]) in balls.iter().zip(places) {
        microtexture_ok(&[
            "synth",
            "--out",
            path(ball),
            &format!("--chrome-ball-at-mm={x},{y}"),
            "--ring2-radius-mm",
            "12",
            "--ring2-height-mm",
            "10",
            "--led-gain-spread",
            "0.2",
            "--led-lobe-exponent",
            "1",
            "--vignetting",
            "0.2",
            "--seed",
            "7",
        ]);
    }
    let calibrate = |name: &str| {
        let profile = d.join(format!("{name}.json"));
        let mut args = vec!["calibrate", "ring"];
        args.extend(balls.iter().map(|b| path(b)));
        args.extend([
            "--ball-diameter-mm",
            "3",
            "--pixel-size-mm",
            "0.015",
            "--profile",
        ]);
        args.push(path(&profile));
        let details = d.join(format!("{name}-calibration.json"));
        args.extend(["--out", path(&details)]);
        (microtexture(&args), profile)
    };
    // Without masks the first folder's silhouette is not found, and the message names the
    // folder's images and what finds the ball instead.
    let (result, profile) = calibrate("unmasked");
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("no ball found")
            && stderr.contains(path(&balls[0]))
            && stderr.contains("\"mask\""),
        "{stderr}"
    );
    assert!(!profile.exists());

    // Each folder's mask: the ball's disc as a user paints it, 0/255.
    for (ball, [cx, cy]) in balls.iter().zip(places) {
        let disc = image::GrayImage::from_fn(w as u32, h as u32, |col, row| {
            let x = (col as f64 + 0.5 - w as f64 / 2.0) * pixel - cx;
            let y = (h as f64 / 2.0 - row as f64 - 0.5) * pixel - cy;
            image::Luma([if x.hypot(y) < 1.5 { 255 } else { 0 }])
        });
        disc.save(ball.join("mask.png")).unwrap();
    }
    let (result, profile) = calibrate("masked");
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(result.status.success(), "{stderr}");
    assert!(
        stderr.contains("silhouette from") && stderr.contains("mask.png"),
        "{stderr}"
    );
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    let calibrated = read(&profile);
    let lights = calibrated["point_lights"].as_array().unwrap();
    assert_eq!(lights.len(), 16);
    // The LEDs as drawn: 8 at 10.25 mm radius, 20 mm high from azimuth 0; 8 at 12 mm, 10 mm
    // high from 22.5° (counter-clockwise from +x).
    let truth = (0..16).map(|k| {
        let (radius, height, first) = if k < 8 {
            (10.25, 20.0, 0.0)
        } else {
            (12.0, 10.0, 22.5)
        };
        let azimuth = (first + 45.0 * (k % 8) as f64).to_radians();
        [radius * azimuth.cos(), radius * azimuth.sin(), height]
    });
    let worst = lights
        .iter()
        .zip(truth)
        .map(|(light, t)| {
            let p = light["position_mm"].as_array().unwrap();
            (0..3)
                .map(|i| (p[i].as_f64().unwrap() - t[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    eprintln!("two rings, 8-bit sRGB chrome balls with masks: worst LED {worst:.3} mm off");
    assert!(worst <= 0.3, "{worst:.3} mm");
    let details = read(&d.join("masked-calibration.json"));
    assert_eq!(
        details["balls"][1]["silhouette"],
        path(&balls[1].join("mask.png"))
    );

    // A second mask in a folder, or a mask of another size, is refused naming the files.
    std::fs::copy(balls[2].join("mask.png"), balls[2].join("old-mask.png")).unwrap();
    let (result, _) = calibrate("two-masks");
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(path(&balls[2])) && stderr.contains("mask.png, old-mask.png"),
        "{stderr}"
    );
    std::fs::remove_file(balls[2].join("old-mask.png")).unwrap();
    image::GrayImage::new(320, 240)
        .save(balls[3].join("mask.png"))
        .unwrap();
    let (result, _) = calibrate("small-mask");
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(path(&balls[3].join("mask.png"))) && stderr.contains("320×240"),
        "{stderr}"
    );
}

/// Little-endian binary STL: every vertex.
fn stl_vertices(path: &Path) -> Vec<[f32; 3]> {
    let bytes = std::fs::read(path).unwrap();
    let count = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert_eq!(bytes.len(), 84 + 50 * count);
    let f = |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
    (0..count)
        .flat_map(|t| (0..3).map(move |v| 84 + 50 * t + 12 + 12 * v))
        .map(|at| [f(at), f(at + 4), f(at + 8)])
        .collect()
}

#[test]
fn an_instrument_file_with_non_square_pixels_and_holes_opens_in_analyze_print_and_remix() {
    use microtexture::formats::{x3p, InstrumentFormat, Metadata, Topography};
    // 60 × 40 points of 2 × 5 µm, a non-periodic relief with a hole of non-measured points
    // (a disc of radius 6 px around column 20, row 15), written as X3P.
    let (w, h, dx, dy) = (60usize, 40usize, 2e-6, 5e-6);
    let inside = |c: usize, r: usize| (c as f64 - 20.0).powi(2) + (r as f64 - 15.0).powi(2) < 36.0;
    let holes = (0..w * h).filter(|i| inside(i % w, i / w)).count();
    let topography = Topography {
        heights_m: microtexture::Grid::from_fn(w, h, |c, r| {
            if inside(c, r) {
                f64::NAN
            } else {
                let (x, y) = (c as f64 * dx, r as f64 * dy);
                1e-6 * ((x / 17e-6).sin() + (y / 23e-6 + 0.3).cos() * (x / 40e-6))
            }
        }),
        dx_m: dx,
        dy_m: dy,
        metadata: Metadata::new(InstrumentFormat::X3p),
        warnings: Vec::new(),
    };
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("scan.x3p");
    x3p::write(&file, &topography).unwrap();

    let analysis = dir.path().join("analysis");
    microtexture_ok(&[
        "analyze",
        path(&file),
        "--out",
        path(&analysis),
        "--no-plots",
        "--quiet",
    ]);
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(analysis.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(json["pixel_size_mm"].as_f64(), Some(dx * 1e3));
    assert_eq!(json["pixel_size_y_mm"].as_f64(), Some(dy * 1e3));
    assert_eq!(json["non_measured"]["points"].as_u64(), Some(holes as u64));
    assert!(json["non_measured"]["fill"]["points"].as_u64() == Some(holes as u64));

    // The solid spans the pixel centres' rectangle, each axis by its own spacing.
    let stl = dir.path().join("scan.stl");
    let printed = microtexture_ok(&[
        "print",
        path(&file),
        "--out",
        path(&stl),
        "--scale",
        "1",
        "--quiet",
    ]);
    assert!(
        String::from_utf8_lossy(&printed.stderr)
            .contains(&format!("{holes} non-measured points filled")),
        "{}",
        String::from_utf8_lossy(&printed.stderr)
    );
    let vertices = stl_vertices(&stl);
    let extent = |k: usize| {
        let (lo, hi) = vertices
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), v| (a.min(v[k]), b.max(v[k])));
        (hi - lo) as f64
    };
    let (ex, ey) = ((w - 1) as f64 * dx * 1e3, (h - 1) as f64 * dy * 1e3);
    assert!((extent(0) - ex).abs() < 1e-6 * ex, "{} vs {ex}", extent(0));
    assert!((extent(1) - ey).abs() < 1e-6 * ey, "{} vs {ey}", extent(1));

    // Remixing needs square pixels: refused, naming the file and both spacings.
    let refused = microtexture(&[
        "remix",
        "tile",
        path(&file),
        "--out",
        path(&dir.path().join("tile")),
    ]);
    assert!(!refused.status.success());
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(
        message.contains("scan.x3p") && message.contains("non-square pixels"),
        "{message}"
    );
    assert!(!dir.path().join("tile").exists());
}

/// `characterize` and `gltf` run as commands of the binary (beside its interrupt handler):
/// their files are written, a second run into them is refused without `--force`, and the glTF
/// binary starts with the GLB header and states its own length.
#[test]
fn characterize_and_gltf_write_their_files_and_refuse_to_replace_them_unasked() {
    let dir = tempfile::tempdir().unwrap();
    let profile = workspace().join("samples/profiles/calibrated.json");
    let out = dir.path().join("limits");
    let args = [
        "characterize",
        "--profile",
        path(&profile),
        "--out",
        path(&out),
        "--size",
        "160x120",
        "--quiet",
    ];
    microtexture_ok(&args);
    let limits: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("characterization.json")).unwrap()).unwrap();
    assert!(limits.is_object(), "{limits}");
    let again = microtexture(&args);
    assert_eq!(again.status.code(), Some(1));

    let texture = dir.path().join("texture");
    microtexture_ok(&[
        "reconstruct",
        path(&twill_sample()),
        "--out",
        path(&texture),
        "--quiet",
    ]);
    let glb = dir.path().join("twill.glb");
    let args = ["gltf", path(&texture), "--out", path(&glb), "--quiet"];
    microtexture_ok(&args);
    let bytes = std::fs::read(&glb).unwrap();
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
        bytes.len()
    );
    let again = microtexture(&args);
    assert_eq!(again.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&again.stderr).contains("--force"),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
}
