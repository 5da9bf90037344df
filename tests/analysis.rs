//! The areal analysis against independent truth: the ISO 25178 reference fixtures computed by
//! surfalize and Gwyddion (`../shared/fixtures/roughness/`), analytic surfaces, and rendered
//! sandpaper and twill whose construction is known.

use std::path::PathBuf;

use microtexture::analysis::filter::Form;
use microtexture::analysis::{analyze, analyze_height, Analysis, AnalysisOptions};
use microtexture::heightfield::HeightField;
use microtexture::sim::{sample_surface, Surface};
use microtexture::Grid;
use microtexture_e2e::shared_data;
use serde_json::Value;

/// The fixtures' pixel: 1 µm.
const FIXTURE_PIXEL_MM: f64 = 1e-3;

fn fixtures() -> PathBuf {
    shared_data()
        .expect("../shared/ (see README: Test data)")
        .join("fixtures/roughness")
}

/// A fixture's `.f32` map (µm, row-major, row 0 = first row) as a height field in mm.
fn fixture(name: &str) -> HeightField {
    let dir = fixtures();
    let sidecar: Value =
        serde_json::from_slice(&std::fs::read(dir.join(format!("{name}.json"))).unwrap()).unwrap();
    let (w, h) = (
        sidecar["width"].as_u64().unwrap() as usize,
        sidecar["height"].as_u64().unwrap() as usize,
    );
    assert_eq!(sidecar["pixel_size_x"].as_f64(), Some(1.0));
    let bytes = std::fs::read(dir.join(format!("{name}.f32"))).unwrap();
    let heights: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|b| (f32::from_le_bytes(b.try_into().unwrap()) as f64 * 1e-3) as f32)
        .collect();
    HeightField::square(Grid::from_vec(w, h, heights).unwrap(), FIXTURE_PIXEL_MM)
}

/// A tool's results; Python's JSON writes undefined values as `NaN`, read here as null.
fn reference(tool: &str) -> Value {
    let text = std::fs::read_to_string(fixtures().join(format!("{tool}_results.json"))).unwrap();
    serde_json::from_str(&text.replace("NaN", "null")).unwrap()
}

/// `(name in analysis.json, name in the reference, factor from ours to the reference's µm)`.
const SURFALIZE_NAMES: &[(&str, &str, f64)] = &[
    ("Sa_um", "Sa", 1.0),
    ("Sq_um", "Sq", 1.0),
    ("Ssk", "Ssk", 1.0),
    ("Sku", "Sku", 1.0),
    ("Sp_um", "Sp", 1.0),
    ("Sv_um", "Sv", 1.0),
    ("Sz_um", "Sz", 1.0),
    ("Sdq", "Sdq", 1.0),
    ("Sdr_percent", "Sdr", 1.0),
    ("Str", "Str", 1.0),
    ("Sk_um", "Sk", 1.0),
    ("Spk_um", "Spk", 1.0),
    ("Svk_um", "Svk", 1.0),
    ("Smr1_percent", "Smr1", 1.0),
    ("Smr2_percent", "Smr2", 1.0),
    ("Vmp_ml_m2", "Vmp", 1.0),
    ("Vmc_ml_m2", "Vmc", 1.0),
    ("Vvc_ml_m2", "Vvc", 1.0),
    ("Vvv_ml_m2", "Vvv", 1.0),
];

/// Checks every parameter of `ours` against `theirs` (a surfalize or Gwyddion case): 1 %
/// relative, or 10⁻⁴ absolute for values that are nearly zero (Ssk of a symmetric surface);
/// undefined (NaN) must be undefined here too. Returns the failures.
fn compare(
    case: &str,
    ours: &Analysis,
    theirs: &Value,
    names: &[(&str, &str, f64)],
) -> Vec<String> {
    let parameters = ours.to_json()["parameters"].clone();
    let mut failures = Vec::new();
    for &(our_name, their_name, factor) in names {
        let mine = parameters[our_name].as_f64();
        let reference = theirs[their_name].as_f64().filter(|v| v.is_finite());
        let line = format!("{case} {our_name}: ours {mine:?}, reference {reference:?}");
        eprintln!("{line}");
        let agrees = match (mine, reference) {
            (None, None) => true,
            (Some(a), Some(b)) => (a * factor - b).abs() <= (0.01 * b.abs()).max(1e-4),
            _ => false,
        };
        if !agrees {
            failures.push(line);
        }
    }
    failures
}

fn options(form: Form, s_filter_mm: Option<f64>, l_filter_mm: Option<f64>) -> AnalysisOptions {
    AnalysisOptions {
        form,
        s_filter_mm,
        l_filter_mm,
        iso_nesting: false,
    }
}

/// The three cases of the sine-grating fixture and the anisotropic one, as surfalize ran them.
fn fixture_cases() -> Vec<(&'static str, Analysis)> {
    let grating = fixture("synthetic_surface");
    let aniso = fixture("synthetic_aniso");
    vec![
        (
            "raw",
            analyze_height(&grating, &options(Form::None, None, None)).unwrap(),
        ),
        (
            "levelled",
            analyze_height(&grating, &options(Form::Plane, None, None)).unwrap(),
        ),
        // surfalize: level(), then a Gaussian band-pass of 2 µm (S) and 80 µm (L).
        (
            "levelled_SL",
            analyze_height(&grating, &options(Form::Plane, Some(0.002), Some(0.08))).unwrap(),
        ),
        (
            "aniso_raw",
            analyze_height(&aniso, &options(Form::None, None, None)).unwrap(),
        ),
    ]
}

#[test]
#[ignore = "needs ../shared (see README: Test data)"]
fn every_parameter_surfalize_reports_on_the_fixtures_agrees_within_one_percent() {
    let surfalize = reference("surfalize");
    let mut failures = Vec::new();
    for (case, analysis) in fixture_cases() {
        failures.extend(compare(case, &analysis, &surfalize[case], SURFALIZE_NAMES));
        let (sal_mm, their_sal) = (
            analysis.parameters.spatial.sal_mm.unwrap(),
            surfalize[case]["Sal"].as_f64().unwrap(),
        );
        eprintln!(
            "{case} Sal: ours {} µm, surfalize {their_sal} µm",
            sal_mm * 1e3
        );
        // Within one lag (1 µm).
        if (sal_mm * 1e3 - their_sal).abs() > 1.0 {
            failures.push(format!("{case} Sal {} µm vs {their_sal} µm", sal_mm * 1e3));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
#[ignore = "needs ../shared (see README: Test data)"]
fn the_grating_lies_along_y_and_the_anisotropic_field_has_std_120_degrees() {
    let cases = fixture_cases();
    for (case, analysis) in &cases {
        let std = analysis.parameters.spatial.std_deg;
        let summary = &analysis.spectrum.summary;
        eprintln!(
            "{case}: Std {std}°, dominant period {} µm at {}°, lay {}°",
            summary.dominant_period_mm * 1e3,
            summary.dominant_direction_deg,
            summary.lay_direction_deg
        );
        if case.starts_with("aniso") {
            // The field's correlation runs along +30°; its spectrum along +120° (README).
            assert!((std - 120.0).abs() <= 2.0, "{case}: Std {std}°");
        } else {
            // Grating period 32 µm along x: spectrum (and surfalize's Std) at 0°, within one
            // angle step (0.5°, folded at 180°).
            assert!(std.min(180.0 - std) <= 0.5, "{case}: Std {std}°");
            assert!((summary.dominant_period_mm * 1e3 - 32.0).abs() < 1.0);
        }
    }
}

#[test]
#[ignore = "needs ../shared (see README: Test data)"]
fn gwyddion_agrees_where_its_definitions_are_the_same() {
    let gwyddion = reference("gwyddion");
    // Gwyddion reports the excess kurtosis; its `Sku` field already adds 3 back, checked here.
    // The height parameters and Sdq: where the two tools' definitions agree.
    let names = &SURFALIZE_NAMES[..8];
    let mut failures = Vec::new();
    for (case, analysis) in fixture_cases() {
        if let Some(theirs) = gwyddion.get(case) {
            let excess = theirs["Sku_excess_as_reported"].as_f64().unwrap();
            assert!((theirs["Sku"].as_f64().unwrap() - (excess + 3.0)).abs() < 1e-9);
            failures.extend(compare(case, &analysis, theirs, names));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `A·sin(2π(x cos θ + y sin θ)/λ + φ)` on a `w × h` grid (x right, y up, mm) as a height field.
fn oblique_sinusoid(
    (w, h): (usize, usize),
    pixel_size_mm: f64,
    amplitude_mm: f64,
    wavelength_mm: f64,
    direction_deg: f64,
) -> HeightField {
    let (sin, cos) = direction_deg.to_radians().sin_cos();
    let k = std::f64::consts::TAU / wavelength_mm;
    HeightField::square(
        Grid::from_fn(w, h, |c, r| {
            let (x, y) = (c as f64 * pixel_size_mm, -(r as f64) * pixel_size_mm);
            (amplitude_mm * (k * (x * cos + y * sin) + 0.7).sin()) as f32
        }),
        pixel_size_mm,
    )
}

#[test]
fn an_oblique_sinusoid_has_its_analytic_sq_sdq_sal_period_and_direction() {
    // 0.37 mm waves at 30° on 0.01 mm pixels: a non-integer number of periods each way, so
    // the field neither tiles nor is symmetric.
    let (a, lambda, d) = (0.004, 0.37, 0.01);
    let field = oblique_sinusoid((500, 340), d, a, lambda, 30.0);
    let analysis = analyze_height(&field, &options(Form::None, None, None)).unwrap();
    let p = &analysis.parameters;
    let sq_um = a / 2f64.sqrt() * 1e3;
    assert!(
        (p.height.sq_um / sq_um - 1.0).abs() < 0.01,
        "Sq {} vs {sq_um}",
        p.height.sq_um
    );
    // Gradient amplitude A·k, RMS A·k/√2.
    let sdq = a * std::f64::consts::TAU / lambda / 2f64.sqrt();
    assert!(
        (p.hybrid.sdq / sdq - 1.0).abs() < 0.01,
        "Sdq {} vs {sdq}",
        p.hybrid.sdq
    );
    // ACF ∝ cos(2π τ/λ) across the crests: 0.2 at τ = λ·acos(0.2)/2π; within one lag.
    let sal_mm = lambda * 0.2f64.acos() / std::f64::consts::TAU;
    let sal = p.spatial.sal_mm.unwrap();
    assert!((sal - sal_mm).abs() <= d, "Sal {sal} vs {sal_mm}");
    assert!(
        p.spatial.str_ratio.is_err(),
        "crests run across the field: Str undefined"
    );
    let summary = &analysis.spectrum.summary;
    assert!(
        (summary.dominant_period_mm - lambda).abs() < d,
        "period {} vs {lambda}",
        summary.dominant_period_mm
    );
    assert!(
        (summary.dominant_direction_deg - 30.0).abs() < 1.0,
        "{summary:?}"
    );
    assert!(
        (p.spatial.std_deg - 30.0).abs() <= 1.0,
        "Std {}",
        p.spatial.std_deg
    );
    assert!((summary.lay_direction_deg - 120.0).abs() < 1.0);
}

#[test]
fn the_iso_gaussian_passes_half_the_amplitude_of_an_oblique_wave_at_its_cutoff() {
    use microtexture::analysis::filter::gaussian_low_pass;
    let (w, h, d, lambda) = (400, 300, 0.01, 0.41);
    let field = oblique_sinusoid((w, h), d, 1.0, lambda, 60.0);
    let z: Vec<f64> = field
        .heights_mm
        .as_slice()
        .iter()
        .map(|&v| v as f64)
        .collect();
    let low = gaussian_low_pass(&z, (w, h), (d, d), lambda);
    // Amplitude ratio in the interior, beyond the kernel's reach (4σ ≈ 0.75 λ ≈ 31 px).
    let interior = |v: &[f64]| {
        let (mut sum, mut n) = (0.0, 0);
        for r in 50..h - 50 {
            for c in 50..w - 50 {
                sum += v[r * w + c].powi(2);
                n += 1;
            }
        }
        (sum / n as f64).sqrt()
    };
    let transmission = interior(&low) / interior(&z);
    assert!(
        (transmission - 0.5).abs() < 0.01,
        "transmission {transmission}"
    );
}

#[test]
fn the_psd_integrates_to_sq_squared() {
    // A wave that does not tile the field: the decomposition removes the border cross, not the
    // wave's energy.
    let wave = oblique_sinusoid((500, 340), 0.01, 0.004, 0.37, 30.0);
    let twill = sample_surface(Surface::Twill, 640, 480, 0.015, 3).unwrap();
    for (name, field) in [("wave", &wave), ("twill", twill.height_field())] {
        let analysis = analyze_height(field, &AnalysisOptions::default()).unwrap();
        let sq_mm = analysis.parameters.height.sq_um * 1e-3;
        let summary = &analysis.spectrum.summary;
        let ratio = summary.psd_integral_mm2 / (sq_mm * sq_mm);
        eprintln!(
            "{name}: PSD integral / Sq² = {ratio}; periodic component's share of the variance {}",
            summary.periodic_variance_fraction
        );
        assert!((ratio - 1.0).abs() < 0.01, "{name}: {ratio}");
    }
}

#[test]
fn sandpaper_of_finer_grit_has_strictly_smaller_sa_and_sq_for_every_seed() {
    use microtexture::sim::{sample_analytic, AnalyticSurface};
    use microtexture::Provenance;
    // Coarse to fine: grains 1.2, 1, 0.7, 0.5, 0.35 times the default sandpaper's.
    let grain_scales = [1.2, 1.0, 0.7, 0.5, 0.35];
    for seed in [1, 2, 3] {
        let mut previous: Option<(f64, f64)> = None;
        for scale in grain_scales {
            let surface = AnalyticSurface::sandpaper(seed, scale).unwrap();
            let texture =
                sample_analytic(&surface, (640, 480), 0.015, Provenance::new("test")).unwrap();
            let p = analyze(&texture, &AnalysisOptions::default())
                .unwrap()
                .parameters
                .height;
            eprintln!(
                "seed {seed}, grain scale {scale}: Sa {:.3} µm, Sq {:.3} µm",
                p.sa_um, p.sq_um
            );
            if let Some((sa, sq)) = previous {
                assert!(p.sa_um < sa && p.sq_um < sq, "seed {seed}, scale {scale}");
            }
            previous = Some((p.sa_um, p.sq_um));
        }
    }
}

#[test]
fn a_twill_dominant_period_is_its_weave_period_within_one_pixel() {
    for seed in [1, 5, 9] {
        let texture = sample_surface(Surface::Twill, 640, 480, 0.015, seed).unwrap();
        let analysis = analyze(&texture, &AnalysisOptions::default()).unwrap();
        let s = &analysis.spectrum.summary;
        eprintln!(
            "twill seed {seed}: period {} mm at {}°, Std {}°",
            s.dominant_period_mm, s.dominant_direction_deg, analysis.parameters.spatial.std_deg
        );
        // Yarn pitch 0.5 mm (rust-core/src/sim/surfaces.rs), pixels of 0.015 mm.
        assert!((s.dominant_period_mm - 0.5).abs() < 0.015, "seed {seed}");
    }
}

/// surfalize's Spd (µm⁻²) and Spc (µm⁻¹) of a raw f32 µm field with `step` µm pixels.
const SURFALIZE_FEATURES: &str = r#"
import json, sys, warnings
import numpy as np
from surfalize import Surface
path, width, height, step = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
z = np.fromfile(path, dtype='<f4').reshape(height, width).astype(float)
warnings.simplefilter('ignore')
s = Surface(z, step, step)
print(json.dumps({"Spd": s.Spd(), "Spc": s.Spc()}))
"#;

#[test]
#[ignore = "needs surfalize (pip)"]
fn feature_parameters_agree_with_surfalize() {
    let dir = tempfile::tempdir().unwrap();
    // Surfaces without plateaus: on the sandpaper's exactly flat ground between grains the
    // order of equal saddles decides ties, and the counts differ by one hill (53 against 54).
    for surface in [Surface::Twill, Surface::Jacquard, Surface::FdmLayers] {
        let texture = sample_surface(surface, 320, 240, 0.015, 4).unwrap();
        let (name, field) = (surface.as_str(), texture.height_field());
        let path = dir.path().join(format!("{name}.f32"));
        let bytes: Vec<u8> = field
            .heights_mm
            .as_slice()
            .iter()
            .flat_map(|z| ((*z as f64 * 1e3) as f32).to_le_bytes())
            .collect();
        std::fs::write(&path, bytes).unwrap();
        let output = std::process::Command::new("python3")
            .args(["-c", SURFALIZE_FEATURES])
            .arg(&path)
            .args(["320", "240", "15"])
            .output()
            .expect("python3");
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        // Python's JSON writes an undefined Spc (no interior hill) as NaN.
        let theirs: Value =
            serde_json::from_str(&String::from_utf8_lossy(&output.stdout).replace("NaN", "null"))
                .unwrap();
        let ours = analyze_height(field, &options(Form::None, None, None))
            .unwrap()
            .parameters
            .features;
        let their_spd = theirs["Spd"].as_f64().unwrap() * 1e6;
        let their_spc = theirs["Spc"].as_f64().map(|v| v * 1e3);
        eprintln!(
            "{name}: Spd {} vs surfalize {their_spd} per mm², Spc {:?} vs {their_spc:?} per mm",
            ours.spd_per_mm2, ours.spc_per_mm
        );
        assert!(
            (ours.spd_per_mm2 - their_spd).abs() <= 0.01 * their_spd,
            "{name} Spd"
        );
        match (ours.spc_per_mm, their_spc) {
            (Ok(a), Some(b)) => assert!((a / b - 1.0).abs() < 0.01, "{name} Spc {a} vs {b}"),
            (Err(_), None) => {}
            (a, b) => panic!("{name} Spc: ours {a:?}, surfalize {b:?}"),
        }
    }
}

#[test]
fn a_stylus_sliding_across_a_sinusoid_feels_speed_over_period_and_all_its_variance() {
    use microtexture::analysis::haptic::{HapticCard, HapticOptions};
    // Waves of 0.37 mm along x (crests along y), 13.5 periods across the field: it does not
    // tile, so the decomposition's leakage is part of what is checked.
    let (a, lambda) = (0.004, 0.37);
    let field = oblique_sinusoid((500, 340), 0.01, a, lambda, 0.0);
    let analysis = analyze_height(&field, &options(Form::None, None, None)).unwrap();
    let variance = a * a / 2.0;
    for speed_mm_s in [50.0, 200.0] {
        for (direction_deg, spatial_frequency) in [
            (0.0, 1.0 / lambda),
            (60.0, 0.5 / lambda),
            (180.0, 1.0 / lambda),
        ] {
            let card = HapticCard::new(
                &analysis,
                &HapticOptions {
                    speed_mm_s,
                    direction_deg,
                },
            )
            .unwrap();
            let v = &card.vibration;
            let peak = v.peak_frequency_hz.unwrap();
            let expected = speed_mm_s * spatial_frequency;
            eprintln!(
                "v {speed_mm_s} mm/s at {direction_deg}°: peak {peak} Hz (expected {expected}, \
                 bins of {} Hz), RMS {} µm",
                v.frequency_step_hz, v.rms_displacement_um
            );
            assert!(
                (peak - expected).abs() <= v.frequency_step_hz,
                "peak {peak} Hz, expected {expected} Hz"
            );
            // Parseval: ∫ S df_t over the vibration plus what does not vary along the path is
            // the wave's variance A²/2.
            let integral: f64 = v.psd_mm2_per_hz.iter().sum::<f64>() * v.frequency_step_hz;
            let total = integral + v.zero_frequency_variance_mm2;
            assert!(
                (total / variance - 1.0).abs() < 0.01,
                "∫S df + zero-frequency variance = {total} mm², A²/2 = {variance} mm²"
            );
            assert!(v.zero_frequency_variance_mm2 < 0.01 * variance);
        }
        // Along the crests there is nothing to feel: the variance is all at zero frequency.
        let along = HapticCard::new(
            &analysis,
            &HapticOptions {
                speed_mm_s,
                direction_deg: 90.0,
            },
        )
        .unwrap();
        let v = &along.vibration;
        assert!(
            (v.zero_frequency_variance_mm2 / variance - 1.0).abs() < 0.01,
            "{}",
            v.zero_frequency_variance_mm2
        );
        assert!(v.rms_displacement_um < 0.1 * a / 2f64.sqrt() * 1e3, "{v:?}");
    }
}

#[test]
fn the_vibration_spectrum_is_the_profile_psd_scaled_by_the_speed() {
    use microtexture::analysis::haptic::{HapticCard, HapticOptions};
    // S(f) = P(f/v)/v: doubling the speed doubles every frequency and halves every density,
    // and leaves the felt variance alone.
    let twill = sample_surface(Surface::Twill, 320, 240, 0.015, 2).unwrap();
    let analysis = analyze(&twill, &AnalysisOptions::default()).unwrap();
    let card = |speed_mm_s| {
        HapticCard::new(
            &analysis,
            &HapticOptions {
                speed_mm_s,
                direction_deg: 30.0,
            },
        )
        .unwrap()
        .vibration
    };
    let (slow, fast) = (card(40.0), card(80.0));
    assert_eq!(slow.frequency_hz.len(), fast.frequency_hz.len());
    for i in 0..slow.frequency_hz.len() {
        assert!((fast.frequency_hz[i] / slow.frequency_hz[i] - 2.0).abs() < 1e-12);
        assert!(
            (fast.psd_mm2_per_hz[i] * 2.0 - slow.psd_mm2_per_hz[i]).abs()
                <= 1e-12 * slow.psd_mm2_per_hz[i].abs().max(1e-300)
        );
    }
    assert!((fast.rms_displacement_um / slow.rms_displacement_um - 1.0).abs() < 1e-9);
    // The felt variance and the zero-frequency rest are the surface's Sq².
    let sq_mm = analysis.parameters.height.sq_um * 1e-3;
    let felt = (slow.rms_displacement_um * 1e-3).powi(2) + slow.zero_frequency_variance_mm2;
    assert!(
        (felt / (sq_mm * sq_mm) - 1.0).abs() < 0.01,
        "{felt} vs {}",
        sq_mm * sq_mm
    );
}

#[test]
fn haptic_options_out_of_range_are_refused_naming_the_field() {
    use microtexture::analysis::haptic::{HapticCard, HapticOptions};
    let field = oblique_sinusoid((64, 48), 0.01, 0.001, 0.1, 0.0);
    let analysis = analyze_height(&field, &AnalysisOptions::default()).unwrap();
    for (speed_mm_s, direction_deg, field) in [
        (0.0, 0.0, "speed_mm_s"),
        (-5.0, 0.0, "speed_mm_s"),
        (f64::NAN, 0.0, "speed_mm_s"),
        (1e9, 0.0, "speed_mm_s"),
        (100.0, f64::INFINITY, "direction_deg"),
    ] {
        let error = HapticCard::new(
            &analysis,
            &HapticOptions {
                speed_mm_s,
                direction_deg,
            },
        )
        .unwrap_err();
        assert!(error.to_string().contains(field), "{error}");
    }
}
