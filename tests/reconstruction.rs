//! End-to-end reconstruction accuracy against rendered ground truth: captures written by
//! `synth` to disk (PNG, capture.json), opened, solved and integrated as a user's would be.

use std::path::Path;

use microtexture::capture::{Capture, Manifest, ManifestFields};
use microtexture::color::Encoding;
use microtexture::formats::maps::BitDepth;
use microtexture::formats::maps::{read_tiff_grid, read_tiff_rgb_grid};
use microtexture::heightfield::HeightField;
use microtexture::integrate::Integration;
use microtexture::lights::{LightModel, Ring};
use microtexture::pipeline::{reconstruct, ReconstructOptions, Reconstruction};
use microtexture::progress::NoProgress;
use microtexture::sim::{self, CaptureSpec, RenderOptions, Surface};
use microtexture_e2e::{height_error_after_plane, mean_angular_error_deg};

struct Truth {
    normals: microtexture::Grid<[f32; 3]>,
    height: HeightField,
    albedo: microtexture::Grid<[f32; 3]>,
}

impl Truth {
    fn normals(&self) -> &microtexture::Grid<[f32; 3]> {
        &self.normals
    }
    fn height_field(&self) -> &HeightField {
        &self.height
    }
    fn albedo(&self) -> &microtexture::Grid<[f32; 3]> {
        &self.albedo
    }
}

fn truth(dir: &Path, pixel_size_mm: f64) -> Truth {
    let gt = dir.join("ground_truth");
    Truth {
        normals: read_tiff_rgb_grid(&gt.join("normals.tiff")).unwrap(),
        height: HeightField::square(
            read_tiff_grid(&gt.join("height.tiff")).unwrap(),
            pixel_size_mm,
        ),
        albedo: read_tiff_rgb_grid(&gt.join("albedo.tiff")).unwrap(),
    }
}

fn render(spec: &CaptureSpec) -> (tempfile::TempDir, Capture, Truth) {
    let dir = tempfile::tempdir().unwrap();
    let capture_dir = dir.path().join("capture");
    sim::write_capture(spec, &capture_dir, false).unwrap();
    let capture = Capture::open(&capture_dir).unwrap();
    let truth = truth(&capture_dir, spec.pixel_size_mm);
    (dir, capture, truth)
}

fn solve(capture: &Capture, integration: Integration) -> Reconstruction {
    let options = ReconstructOptions {
        integration,
        ..Default::default()
    };
    reconstruct(capture, &options, &mut NoProgress).unwrap()
}

fn distant_spec(surface: Surface) -> CaptureSpec {
    CaptureSpec {
        surface,
        lights: LightModel::Distant {
            directions: sim::ring_like_distant_directions(8, 60.0),
        },
        render: RenderOptions {
            noise_sigma: 0.0,
            ..CaptureSpec::default().render
        },
        encoding: Encoding::Linear,
        bit_depth: BitDepth::Sixteen,
        ..CaptureSpec::default()
    }
}

#[test]
fn distant_lights_noise_free_twill_is_recovered_to_a_fifth_of_a_degree() {
    let spec = distant_spec(Surface::Twill);
    assert_eq!((spec.width, spec.height), (640, 480));
    let (_dir, capture, truth) = render(&spec);
    let result = solve(&capture, Integration::Poisson);
    let normal_error = mean_angular_error_deg(result.texture.normals(), truth.normals(), 0);
    let (rmse, rms) = height_error_after_plane(result.texture.height_field(), truth.height_field());
    eprintln!(
        "distant twill: normals {normal_error:.4}°, height rmse {rmse:.2e} mm of rms {rms:.2e} mm"
    );
    // The acceptance bounds, and a regression bound near what is measured (0.0006°, 0.4 %).
    assert!(normal_error < 0.2, "mean normal error {normal_error}°");
    assert!(rmse < 0.03 * rms, "height rmse {rmse} mm vs rms {rms} mm");
    assert!(
        normal_error < 0.01 && rmse < 0.01 * rms,
        "regression: {normal_error}°, {rmse} mm"
    );
}

#[test]
fn near_field_model_is_what_makes_a_ring_capture_accurate() {
    // The shipped sample's settings: 8 LEDs 20 mm above the sample, 8-bit sRGB with noise.
    let spec = CaptureSpec::default();
    let (_dir, capture, truth) = render(&spec);
    let ring = solve(&capture, Integration::Poisson);
    let ring_normals = mean_angular_error_deg(ring.texture.normals(), truth.normals(), 0);
    let (ring_rmse, rms) =
        height_error_after_plane(ring.texture.height_field(), truth.height_field());

    // The same images, pretending each LED is a distant light in its direction from the centre.
    let mut fields = capture.manifest().clone().into_fields();
    let LightModel::Ring(Ring { .. }) = &fields.lights else {
        panic!("ring capture expected")
    };
    let model = fields.lights.clone();
    fields.lights = LightModel::Distant {
        directions: (0..model.len())
            .map(|k| model.irradiance(k, 0.0, 0.0).normalize())
            .collect(),
    };
    let manifest = Manifest::new(Path::new("capture.json"), fields).unwrap();
    let as_distant = Capture::new(manifest, capture.frames().to_vec(), None).unwrap();
    let distant = solve(&as_distant, Integration::Poisson);
    let distant_normals = mean_angular_error_deg(distant.texture.normals(), truth.normals(), 0);
    let (distant_rmse, _) =
        height_error_after_plane(distant.texture.height_field(), truth.height_field());
    eprintln!(
        "ring capture: near-field {ring_normals:.3}°, height {:.2}%; as distant {distant_normals:.3}°, height {:.2}%",
        100.0 * ring_rmse / rms,
        100.0 * distant_rmse / rms
    );
    assert!(
        ring_normals < 1.0,
        "near-field normal error {ring_normals}°"
    );
    assert!(
        ring_rmse < 0.05 * rms,
        "near-field height error {ring_rmse} of {rms}"
    );
    assert!(
        distant_normals > 3.0 * ring_normals && distant_normals > 2.0,
        "distant {distant_normals}°"
    );
    assert!(
        distant_rmse > 2.0 * ring_rmse,
        "distant height error {distant_rmse} vs {ring_rmse}"
    );
}

#[test]
fn non_periodic_asymmetric_sandpaper_integrates_without_bowing() {
    let spec = distant_spec(Surface::Sandpaper);
    let (_dir, capture, truth) = render(&spec);
    let poisson = solve(&capture, Integration::Poisson);
    let (rmse, rms) =
        height_error_after_plane(poisson.texture.height_field(), truth.height_field());
    eprintln!(
        "sandpaper: poisson height rmse {:.2}% of rms",
        100.0 * rmse / rms
    );
    assert!(rmse < 0.03 * rms, "height rmse {rmse} vs rms {rms}");
    let periodic = solve(&capture, Integration::FrankotChellappa);
    let (fc_rmse, _) =
        height_error_after_plane(periodic.texture.height_field(), truth.height_field());
    eprintln!(
        "sandpaper: frankot-chellappa height rmse {:.2}% of rms",
        100.0 * fc_rmse / rms
    );
    assert!(
        fc_rmse > rmse,
        "the periodic integrator should not beat Poisson on a non-periodic field"
    );
}

#[test]
fn jacquard_colour_pattern_does_not_leak_into_relief_and_albedo_is_recovered() {
    let spec = distant_spec(Surface::Jacquard);
    let (_dir, capture, truth) = render(&spec);
    let result = solve(&capture, Integration::Poisson);
    let normal_error = mean_angular_error_deg(result.texture.normals(), truth.normals(), 0);
    let (rmse, rms) = height_error_after_plane(result.texture.height_field(), truth.height_field());
    let albedo_error = result
        .texture
        .albedo()
        .as_slice()
        .iter()
        .zip(truth.albedo().as_slice())
        .flat_map(|(a, t)| (0..3).map(move |c| (a[c] - t[c]).abs() / t[c].max(0.05)))
        .fold(0f32, f32::max);
    eprintln!("jacquard: normals {normal_error:.4}°, height {:.2}%, max albedo rel. error {albedo_error:.4}", 100.0 * rmse / rms);
    assert!(normal_error < 0.01, "{normal_error}°");
    assert!(rmse < 0.01 * rms, "{rmse} of {rms}");
    assert!(albedo_error < 0.01, "albedo relative error {albedo_error}");
}

#[test]
fn dark_frame_removes_ambient_light() {
    let mut spec = CaptureSpec {
        dark_frame: true,
        ..CaptureSpec::default()
    };
    spec.render.ambient = 0.08;
    let (_dir, capture, truth) = render(&spec);
    let with_dark = solve(&capture, Integration::Poisson);
    let mut fields = capture.manifest().clone().into_fields();
    (fields.dark, fields.flat_field) = (None, None);
    let without = Capture::new(
        Manifest::new(Path::new("capture.json"), fields).unwrap(),
        capture.frames().to_vec(),
        None,
    )
    .unwrap();
    let ignored = solve(&without, Integration::Poisson);
    let e_dark = mean_angular_error_deg(with_dark.texture.normals(), truth.normals(), 0);
    let e_ignored = mean_angular_error_deg(ignored.texture.normals(), truth.normals(), 0);
    eprintln!("ambient 0.08: with dark frame {e_dark:.3}°, without {e_ignored:.3}°");
    assert!(e_dark < 1.0, "with dark frame {e_dark}°");
    assert!(
        e_ignored > 2.0 * e_dark,
        "ignoring ambient light should hurt: {e_ignored}° vs {e_dark}°"
    );
}

/// A capture of `surface` under LEDs at `positions_mm` with true relative `gains`, rendered in
/// memory and described to the solver by `point_lights` with the `stated` intensities.
fn point_light_capture(
    positions_mm: &[[f64; 3]],
    gains: &[f64],
    stated: &[f64],
) -> (Capture, Truth) {
    let (w, h, pixel) = (320, 240, 0.03);
    let sample = sim::sample_surface(Surface::Twill, w, h, pixel, 5).unwrap();
    let model = LightModel::Points {
        positions_mm: positions_mm.iter().map(|p| (*p).into()).collect(),
        intensities: gains.to_vec(),
    };
    let stated = LightModel::Points {
        positions_mm: positions_mm.iter().map(|p| (*p).into()).collect(),
        intensities: stated.to_vec(),
    };
    let truth = Truth {
        normals: sample.normals().clone(),
        height: sample.height_field().clone(),
        albedo: sample.albedo().clone(),
    };
    (in_memory_capture(&sample, &model, stated), truth)
}

/// `sample` rendered noise-free under `rendered` into linear f32 frames, described to the solver
/// by `stated`.
fn in_memory_capture(
    sample: &microtexture::Texture,
    rendered: &LightModel,
    stated: LightModel,
) -> Capture {
    use microtexture::capture::{Frame, Samples};
    let (w, h) = (
        sample.height_field().width(),
        sample.height_field().height(),
    );
    let frames: Vec<Frame> = sim::render(sample, rendered, &RenderOptions::default())
        .iter()
        .map(|image| Frame {
            width: w,
            height: h,
            channels: 3,
            samples: Samples::F32(image.as_slice().iter().flatten().copied().collect()),
        })
        .collect();
    let fields = ManifestFields {
        pixel_size_mm: sample.pixel_size_mm(),
        encoding: Encoding::Linear,
        lights: stated,
        images: (0..frames.len()).map(|k| format!("led_{k}.png")).collect(),
        dark: None,
        flat_field: None,
    };
    let manifest = Manifest::new(Path::new("capture.json"), fields).unwrap();
    Capture::new(manifest, frames, None).unwrap()
}

#[test]
fn point_lights_with_calibrated_intensities_fix_uneven_leds() {
    // Eight LEDs off a perfect ring (as calibrated positions would be) with ±20 % gains.
    let positions: Vec<[f64; 3]> = (0..8)
        .map(|k| {
            let a = (k as f64 * 45.0 + 7.0 * (k % 3) as f64).to_radians();
            let r = 10.0 + 0.3 * (k % 2) as f64;
            [r * a.cos(), r * a.sin(), 19.5 + 0.2 * k as f64]
        })
        .collect();
    let gains = [1.2, 0.85, 1.0, 0.8, 1.15, 0.95, 1.05, 0.9];
    let (calibrated, truth) = point_light_capture(&positions, &gains, &gains);
    let (nominal, _) = point_light_capture(&positions, &gains, &[1.0; 8]);
    let good = mean_angular_error_deg(
        solve(&calibrated, Integration::Poisson).texture.normals(),
        truth.normals(),
        0,
    );
    let bad = mean_angular_error_deg(
        solve(&nominal, Integration::Poisson).texture.normals(),
        truth.normals(),
        0,
    );
    eprintln!(
        "point lights with ±20 % gains: intensities stated {good:.3}°, assumed equal {bad:.3}°"
    );
    assert!(good < 0.1, "{good}°");
    assert!(
        bad > 1.0 && bad > 10.0 * good,
        "unequal LEDs should matter: {bad}° vs {good}°"
    );
}

#[test]
fn point_lights_at_the_ring_positions_solve_exactly_like_the_ring() {
    let capture = Capture::open(&microtexture_e2e::twill_sample()).unwrap();
    let LightModel::Ring(ring) = &capture.manifest().lights else {
        panic!("the sample is a ring capture")
    };
    let mut fields = capture.manifest().clone().into_fields();
    fields.lights = LightModel::Points {
        positions_mm: ring.positions_mm(),
        intensities: vec![1.0; ring.count],
    };
    let points = Manifest::new(Path::new("capture.json"), fields).unwrap();
    // Through the manifest text, as a user's capture.json would arrive.
    let (parsed, warnings) =
        microtexture::capture::Manifest::parse(&points.to_json(), Path::new("capture.json"))
            .unwrap();
    assert!(warnings.is_empty());
    assert_eq!(parsed, points);
    let as_points = Capture::new(parsed, capture.frames().to_vec(), None).unwrap();
    let (a, b) = (
        solve(&capture, Integration::Poisson),
        solve(&as_points, Integration::Poisson),
    );
    assert_eq!(a.texture.normals(), b.texture.normals());
    assert_eq!(
        a.texture.height_field().heights_mm,
        b.texture.height_field().heights_mm
    );
}

/// `sample` with `added(x_mm, y_mm) = (height_mm, [∂h/∂x, ∂h/∂y])` added to its height and its
/// normals tilted to match (x right, y up from the top-left pixel centre).
fn with_added_relief(
    sample: &microtexture::Texture,
    added: impl Fn(f64, f64) -> (f64, [f64; 2]),
) -> microtexture::Texture {
    let pixel = sample.pixel_size_mm();
    let at = |col: usize, row: usize| added(col as f64 * pixel, -(row as f64) * pixel);
    let height = sample.height_field();
    let heights = microtexture::Grid::from_fn(height.width(), height.height(), |c, r| {
        (*height.heights_mm.get(c, r) as f64 + at(c, r).0) as f32
    });
    let normals = microtexture::Grid::from_fn(height.width(), height.height(), |c, r| {
        let n = sample.normals().get(c, r).map(|v| v as f64);
        let [gx, gy] = at(c, r).1;
        let m = [-(-n[0] / n[2] + gx), -(-n[1] / n[2] + gy), 1.0];
        let length = (m[0] * m[0] + m[1] * m[1] + 1.0).sqrt();
        m.map(|v| (v / length) as f32)
    });
    microtexture::Texture::new(
        HeightField::square(heights, pixel),
        normals,
        sample.albedo().clone(),
        microtexture::Provenance::new("test"),
    )
    .unwrap()
}

/// RMS difference of two height fields over the pixels at least `margin` from every border, mm.
fn rms_difference_mm(a: &HeightField, b: &[f64], margin: usize) -> f64 {
    let (w, h) = (a.width(), a.height());
    let (mut sum, mut count) = (0.0, 0usize);
    for row in margin..h - margin {
        for col in margin..w - margin {
            sum += (*a.heights_mm.get(col, row) as f64 - b[row * w + col]).powi(2);
            count += 1;
        }
    }
    (sum / count as f64).sqrt()
}

fn distant_reconstruction(
    sample: &microtexture::Texture,
    options: ReconstructOptions,
) -> HeightField {
    let lights = LightModel::Distant {
        directions: sim::ring_like_distant_directions(8, 50.0),
    };
    let capture = in_memory_capture(sample, &lights, lights.clone());
    reconstruct(&capture, &options, &mut NoProgress)
        .unwrap()
        .texture
        .height_field()
        .clone()
}

#[test]
fn form_removal_takes_a_tilt_and_a_bow_out_of_the_stored_height_and_leaves_the_sandpaper() {
    use microtexture::analysis::filter::{remove_form, Form};
    let sample = sim::sample_surface(Surface::Sandpaper, 480, 360, 0.015, 3).unwrap();
    let truth = sample.height_field();
    let relief_rms_mm = truth.rms_mm();
    // A 3° tilt (0.37 mm across the field, ~25× the relief) and a bow of 0.1 mm, both off-axis.
    let tilt = |x: f64, y: f64| (0.05 * x - 0.02 * y, [0.05, -0.02]);
    let (cx, cy) = (3.0, -2.0);
    let bow = move |x: f64, y: f64| {
        let (u, v) = (x - cx, y - cy);
        let (h, [gx, gy]) = tilt(x, y);
        (
            h + 0.008 * u * u + 0.003 * u * v + 0.005 * v * v,
            [gx + 0.016 * u + 0.003 * v, gy + 0.003 * u + 0.01 * v],
        )
    };
    let cases = [
        ("tilt", with_added_relief(&sample, tilt), Form::Plane),
        (
            "tilt and bow",
            with_added_relief(&sample, bow),
            Form::Polynomial(2),
        ),
    ];
    for (name, scanned, form) in cases {
        // The truth is the sandpaper alone after the same F-operator: the added relief is a
        // polynomial of its degree, so any form removal of the scan must land there.
        let expected = remove_form(truth, form).unwrap();
        let levelled = distant_reconstruction(
            &scanned,
            ReconstructOptions {
                form,
                ..Default::default()
            },
        );
        let raw = distant_reconstruction(&scanned, ReconstructOptions::default());
        let error = rms_difference_mm(&levelled, &expected, 0);
        let unlevelled = rms_difference_mm(&raw, &expected, 0);
        eprintln!(
            "{name}, form {}: height rmse {error:.2e} mm of {relief_rms_mm:.2e} mm relief \
             ({:.1} %); without the form {unlevelled:.2e} mm",
            form.name(),
            100.0 * error / relief_rms_mm
        );
        assert!(error < 0.05 * relief_rms_mm, "{name}: {error} mm");
        assert!(unlevelled > 5.0 * relief_rms_mm, "{name}: {unlevelled} mm");
    }
}

#[test]
fn the_l_filter_passes_half_of_a_wave_at_its_nesting_index_as_iso_16610_61_says() {
    // Three waves of 10 µm added to a sandpaper, at λc/3, λc and 3λc in three directions; the
    // stored height minus that of the sandpaper alone (both L-filtered) holds each wave times
    // the filter's transmission 1 − 2^−(λc/λ)² (ISO 16610-61: 50 % at λc).
    let (lambda_c, amplitude) = (1.5, 0.01);
    let waves = [
        (lambda_c / 3.0, 20f64),
        (lambda_c, 75.0),
        (3.0 * lambda_c, 140.0),
    ];
    let wave_vectors: Vec<[f64; 2]> = waves
        .iter()
        .map(|&(lambda, angle_deg)| {
            let k = std::f64::consts::TAU / lambda;
            let a = angle_deg.to_radians();
            [k * a.cos(), k * a.sin()]
        })
        .collect();
    let phase = |k: &[f64; 2], x: f64, y: f64| k[0] * x + k[1] * y + 0.4;
    let sample = sim::sample_surface(Surface::Sandpaper, 640, 480, 0.015, 8).unwrap();
    let waved = with_added_relief(&sample, |x, y| {
        wave_vectors.iter().fold((0.0, [0.0, 0.0]), |(h, g), k| {
            let p = phase(k, x, y);
            (
                h + amplitude * p.sin(),
                [
                    g[0] + amplitude * k[0] * p.cos(),
                    g[1] + amplitude * k[1] * p.cos(),
                ],
            )
        })
    });
    let options = ReconstructOptions {
        l_filter_mm: Some(lambda_c),
        ..Default::default()
    };
    let with = distant_reconstruction(&waved, options);
    let without = distant_reconstruction(&sample, options);
    // Least-squares sine and cosine amplitudes of each wave in the interior, λc from the
    // borders, where the filter's kernel (4σ = 0.75 λc) does not reach the reflected edge.
    let pixel = 0.015;
    let margin = (lambda_c / pixel).ceil() as usize;
    let (w, h) = (640, 480);
    let basis = |col: usize, row: usize| -> Vec<f64> {
        let (x, y) = (col as f64 * pixel, -(row as f64) * pixel);
        wave_vectors
            .iter()
            .flat_map(|k| [phase(k, x, y).sin(), phase(k, x, y).cos()])
            .collect()
    };
    let n = 2 * waves.len();
    let mut normal = microtexture::nalgebra::DMatrix::<f64>::zeros(n, n);
    let mut rhs = microtexture::nalgebra::DVector::<f64>::zeros(n);
    for row in margin..h - margin {
        for col in margin..w - margin {
            let b = basis(col, row);
            let d = (*with.heights_mm.get(col, row) - *without.heights_mm.get(col, row)) as f64;
            for i in 0..n {
                rhs[i] += b[i] * d;
                for j in 0..n {
                    normal[(i, j)] += b[i] * b[j];
                }
            }
        }
    }
    let fit = normal.cholesky().unwrap().solve(&rhs);
    for (i, &(lambda, _)) in waves.iter().enumerate() {
        let transmission = fit[2 * i].hypot(fit[2 * i + 1]) / amplitude;
        let iso = 1.0 - 0.5f64.powf((lambda_c / lambda).powi(2));
        eprintln!("λ = {lambda:.2} mm: transmission {transmission:.4}, ISO 16610-61 {iso:.4}");
        assert!(
            (transmission - iso).abs() < 0.01,
            "λ = {lambda} mm: {transmission} vs {iso}"
        );
    }
}

/// The heights of `normals` by `tests/oracles/integrate_lsqr.py`: the gradient equations solved
/// as one sparse least-squares problem in scipy, a design independent of the library's DCT
/// Poisson solve.
fn sparse_least_squares_heights(
    python: &str,
    normals: &microtexture::Grid<[f32; 3]>,
    pixel_size_mm: f64,
) -> HeightField {
    let dir = tempfile::tempdir().unwrap();
    let (w, h) = (normals.width(), normals.height());
    let bytes: Vec<u8> = normals
        .as_slice()
        .iter()
        .flatten()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let (input, output) = (
        dir.path().join("normals.f32"),
        dir.path().join("height.f64"),
    );
    std::fs::write(&input, bytes).unwrap();
    let script = microtexture_e2e::workspace().join("tests/oracles/integrate_lsqr.py");
    let run = std::process::Command::new(python)
        .arg(&script)
        .arg(&input)
        .arg(w.to_string())
        .arg(h.to_string())
        .arg(pixel_size_mm.to_string())
        .arg(&output)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let heights: Vec<f32> = std::fs::read(&output)
        .unwrap()
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()) as f32)
        .collect();
    HeightField::square(
        microtexture::Grid::from_vec(w, h, heights).unwrap(),
        pixel_size_mm,
    )
}

#[test]
#[ignore = "needs python3 with numpy and scipy (see ARCHITECTURE.md: where the data and the tests come from)"]
fn poisson_integration_is_as_accurate_as_an_independent_sparse_least_squares_integration() {
    let python = microtexture_e2e::python_with_scipy()
        .expect("python3 with numpy and scipy (pip install numpy scipy)");
    // Non-periodic, non-symmetric sandpaper (a sign error in x or y, or a boundary condition
    // that assumes periodicity, would show), solved from a noisy capture under distant lights.
    let spec = CaptureSpec {
        width: 240,
        height: 180,
        render: RenderOptions {
            noise_sigma: 0.002,
            ..CaptureSpec::default().render
        },
        ..distant_spec(Surface::Sandpaper)
    };
    let (_dir, capture, truth) = render(&spec);
    let ours = solve(&capture, Integration::Poisson);
    let oracle = sparse_least_squares_heights(python, ours.texture.normals(), spec.pixel_size_mm);
    let (ours_rmse, rms) =
        height_error_after_plane(ours.texture.height_field(), truth.height_field());
    let (oracle_rmse, _) = height_error_after_plane(&oracle, truth.height_field());
    let (apart, _) = height_error_after_plane(ours.texture.height_field(), &oracle);
    eprintln!(
        "sandpaper 240×180: height RMSE / RMS poisson {:.3} %, sparse least squares {:.3} %, \
         apart {:.3} %",
        100.0 * ours_rmse / rms,
        100.0 * oracle_rmse / rms,
        100.0 * apart / rms
    );
    // The oracle integrates the same normals well: it is a yardstick, not a copy.
    assert!(
        oracle_rmse < 0.05 * rms,
        "oracle {oracle_rmse} vs rms {rms}"
    );
    // Ours is as close to the truth as the independent integration, and close to it.
    assert!(
        ours_rmse <= 1.05 * oracle_rmse + 1e-6 * rms,
        "poisson {ours_rmse} vs sparse least squares {oracle_rmse}"
    );
    assert!(
        apart < 0.02 * rms,
        "poisson and the oracle {apart} apart (rms {rms})"
    );
}
