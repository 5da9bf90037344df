//! The instrument's characteristics (`microtexture::sim::artefacts::characterize`) against truth
//! found by other paths: the measurement noise against the spread of many repeated flats
//! (Monte Carlo, each plane removed by this file's own fit), the lateral period limit against
//! the integrator's analytic transfer, the amplification coefficient against the rendered
//! amplitudes.
//!
//! The artefacts are 192 × 144 pixels rather than a camera's 640 × 480 so that each test stays
//! within seconds: every characteristic asserted here is per pixel (noise, transmission) or per
//! period, and the smaller field holds the same number of pixels per period.

use std::path::Path;
use std::sync::OnceLock;

use microtexture::characteristics::{self, estimate, Characterization};
use microtexture::nalgebra::{DMatrix, DVector};
use microtexture::pipeline::{reconstruct, ReconstructOptions};
use microtexture::progress::NoProgress;
use microtexture::sim::artefacts::{
    artefact_truth, characterize, measure_artefact, render_artefact, Artefact, CharacterizeOptions,
};
use microtexture::{HeightField, Manifest};

const SIZE: (usize, usize) = (192, 144);

fn profile() -> Manifest {
    let path = microtexture_e2e::workspace().join("samples/profiles/ring.json");
    Manifest::read_profile(&path).unwrap().0
}

fn options() -> CharacterizeOptions {
    CharacterizeOptions {
        size: SIZE,
        ..CharacterizeOptions::default()
    }
}

fn characterization() -> &'static Characterization {
    static ONCE: OnceLock<Characterization> = OnceLock::new();
    ONCE.get_or_init(|| characterize(&profile(), "ring.json", &options(), &mut NoProgress).unwrap())
}

/// Heights minus their least-squares plane `a + b·col + c·row`, by this file's own normal
/// equations.
fn detrended(field: &HeightField) -> Vec<f64> {
    let (w, h) = (field.width(), field.height());
    let z = field.heights_mm.as_slice();
    let design = DMatrix::from_fn(w * h, 3, |i, j| match j {
        0 => 1.0,
        1 => (i % w) as f64,
        _ => (i / w) as f64,
    });
    let values = DVector::from_fn(w * h, |i, _| z[i] as f64);
    let coefficients = (design.transpose() * &design)
        .lu()
        .solve(&(design.transpose() * &values))
        .unwrap();
    (values - design * coefficients).iter().copied().collect()
}

#[test]
fn measurement_noise_is_within_20_percent_of_the_spread_of_many_repeated_flats() {
    let manifest = {
        let mut fields = profile().into_fields();
        fields.dark = None;
        Manifest::new(Path::new("ring.json"), fields).unwrap()
    };
    // Truth: the per-pixel standard deviation over 24 independent flats, each plane removed.
    let runs: Vec<Vec<f64>> = (0..24)
        .map(|k| {
            detrended(&measure_artefact(Artefact::Flat, &manifest, &options(), 1000 + k).unwrap())
        })
        .collect();
    let n = runs[0].len();
    let mut variance = 0.0;
    for i in 0..n {
        let mean = runs.iter().map(|r| r[i]).sum::<f64>() / runs.len() as f64;
        variance +=
            runs.iter().map(|r| (r[i] - mean).powi(2)).sum::<f64>() / (runs.len() - 1) as f64;
    }
    let truth_mm = (variance / n as f64).sqrt();
    let reported_mm = characterization().noise_mm;
    eprintln!(
        "noise: reported {:.4} µm, Monte Carlo {:.4} µm",
        reported_mm * 1e3,
        truth_mm * 1e3
    );
    assert!(
        (reported_mm / truth_mm - 1.0).abs() < 0.2,
        "reported {reported_mm} mm, truth {truth_mm} mm"
    );
    // The model a report states without a characterization, from one scan's fit residual.
    let truth = artefact_truth(Artefact::Flat, SIZE, manifest.pixel_size_mm, 0.5).unwrap();
    let capture = render_artefact(&truth, &manifest, 0.003, 77).unwrap();
    let result = reconstruct(&capture, &ReconstructOptions::default(), &mut NoProgress).unwrap();
    let model_mm = characteristics::model_noise_mm(
        &result.diagnostics.residual,
        8,
        0.5,
        &manifest.lights,
        manifest.pixel_size_mm,
    )
    .unwrap();
    eprintln!("noise: model {:.4} µm", model_mm * 1e3);
    assert!(
        (model_mm / truth_mm - 1.0).abs() < 0.3,
        "model {model_mm} mm, truth {truth_mm} mm"
    );
}

#[test]
fn the_lateral_period_limit_is_within_one_preferred_step_of_the_integrators_transfer() {
    let c = characterization();
    for t in &c.transmission {
        eprintln!(
            "period {:.4} mm ({:.2} px): transmission {:.3}",
            t.period_mm,
            t.period_mm / c.pixel_size_mm,
            t.ratio()
        );
    }
    // Truth: the Poisson integrator's edges carry the mean of two slopes, so a sampled sinusoid
    // of wavenumber k comes back scaled by (kΔ/2)/tan(kΔ/2); solve that = 1/2 by bisection.
    let transfer = |theta: f64| theta / theta.tan();
    let (mut lo, mut hi) = (0.1f64, 1.5f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if transfer(mid) > 0.5 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let truth_mm = std::f64::consts::PI / lo * c.pixel_size_mm;
    let (limit_mm, bounded) = c.period_limit_mm.unwrap();
    let nesting = c.period_limit_nesting_mm().unwrap();
    eprintln!(
        "period limit {limit_mm:.4} mm (nesting index {nesting} mm), analytic {truth_mm:.4} mm"
    );
    assert!(
        bounded,
        "the fall below 50 % is inside the periods rendered"
    );
    let steps =
        estimate::preferred_index(nesting) as i64 - estimate::preferred_index(truth_mm) as i64;
    assert!(steps.abs() <= 1, "{steps} preferred steps apart");
    assert_eq!(c.waveband.short_mm, nesting);
}

#[test]
fn the_amplification_coefficient_is_within_2_percent_of_the_rendered_amplitudes() {
    let c = characterization();
    for a in &c.amplitudes {
        eprintln!(
            "amplitude {:.3} µm → {:.3} µm",
            a.true_mm * 1e3,
            a.measured_mm * 1e3
        );
    }
    eprintln!(
        "amplification {:.4}, linearity deviation {:.4} µm; step {:.3} → {:.3} µm",
        c.line.coefficient,
        c.line.max_deviation * 1e3,
        c.step_mm.0 * 1e3,
        c.step_mm.1 * 1e3
    );
    assert!(
        (c.line.coefficient - 1.0).abs() < 0.02,
        "{}",
        c.line.coefficient
    );
    // The step is a second, independent artefact of known height.
    assert!(
        (c.step_mm.1 / c.step_mm.0 - 1.0).abs() < 0.05,
        "{:?}",
        c.step_mm
    );
}
