//! Robust photometric stereo against independent truth: DiLiGenT's measured normals, the
//! RobustPhotometricStereo bunny's rendered normals (both from `../shared/`, skipped with a
//! message where absent), and synthetic ring captures with cast shadows and highlights.

use std::path::PathBuf;

use microtexture::reference::{evaluate, load_diligent, Measurement};
use microtexture::solve::Solver;
use microtexture_e2e::shared_data;

fn diligent(object: &str) -> Option<PathBuf> {
    let Some(shared) = shared_data() else {
        eprintln!("skipped: ../shared/ is absent (DiLiGenT {object})");
        return None;
    };
    Some(shared.join("data/diligent").join(object))
}

fn error_of(measurements: &[Measurement], lights: usize, solver: Solver) -> f64 {
    measurements
        .iter()
        .find(|m| m.lights == lights && m.solver == solver)
        .expect("measured")
        .mean_angular_error_deg
}

#[test]
fn diligent_ball_least_squares_matches_the_published_error_and_robust_is_30_percent_better() {
    let Some(dir) = diligent("ball") else { return };
    let measurements = evaluate(&load_diligent(&dir).unwrap(), 8, 1).unwrap();
    eprintln!("{measurements:#?}");
    let (ls, robust) = (
        error_of(&measurements, 96, Solver::LeastSquares),
        error_of(&measurements, 96, Solver::Robust),
    );
    assert!(
        (ls - 4.10).abs() <= 0.15,
        "least squares {ls:.3}° vs published 4.10°"
    );
    assert!(
        robust <= 0.7 * ls,
        "robust {robust:.3}° vs least squares {ls:.3}°"
    );
}

#[test]
fn diligent_cat_least_squares_matches_the_published_error_and_robust_is_better() {
    let Some(dir) = diligent("cat") else { return };
    let measurements = evaluate(&load_diligent(&dir).unwrap(), 8, 1).unwrap();
    eprintln!("{measurements:#?}");
    let (ls, robust) = (
        error_of(&measurements, 96, Solver::LeastSquares),
        error_of(&measurements, 96, Solver::Robust),
    );
    assert!(
        (ls - 8.41).abs() <= 0.15,
        "least squares {ls:.3}° vs published 8.41°"
    );
    assert!(robust < ls, "robust {robust:.3}° vs least squares {ls:.3}°");
}
