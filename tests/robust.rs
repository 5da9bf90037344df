//! Robust photometric stereo against independent truth: DiLiGenT's measured normals, the
//! RobustPhotometricStereo bunny's rendered normals (both from `../shared/`, skipped with a
//! message where absent), and synthetic ring captures with cast shadows and highlights.

use std::path::PathBuf;

use microtexture::reference::{evaluate, load_bunny, load_diligent, Measurement};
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

/// The bunny variant `name` unpacked into a temporary folder (the tarballs stay in
/// `../shared/`), with the folder holding lights, ground truth and mask.
fn bunny(name: &str) -> Option<(tempfile::TempDir, PathBuf, PathBuf)> {
    let Some(shared) = shared_data() else {
        eprintln!("skipped: ../shared/ is absent (bunny {name})");
        return None;
    };
    let data = shared.join("data/bunny");
    let unpacked = tempfile::tempdir().unwrap();
    let status = std::process::Command::new("tar")
        .arg("-xzf")
        .arg(data.join(format!("{name}.tar.gz")))
        .arg("-C")
        .arg(unpacked.path())
        .status();
    if !status.is_ok_and(|s| s.success()) {
        eprintln!("skipped: cannot unpack {name}.tar.gz with tar");
        return None;
    }
    let images = unpacked.path().join(name);
    Some((unpacked, images, data))
}

fn bunny_errors(name: &str) -> Option<(f64, f64)> {
    let (_unpacked, images, data) = bunny(name)?;
    let measurements = evaluate(&load_bunny(&images, &data).unwrap(), 0, 1).unwrap();
    eprintln!("{measurements:#?}");
    let lights = measurements[0].lights;
    Some((
        error_of(&measurements, lights, Solver::LeastSquares),
        error_of(&measurements, lights, Solver::Robust),
    ))
}

#[test]
fn bunny_with_cast_shadows_robust_reaches_3_5_degrees() {
    let Some((ls, robust)) = bunny_errors("bunny_lambert") else {
        return;
    };
    // The RobustPhotometricStereo repository's own least squares gives 4.16° here.
    assert!((ls - 4.16).abs() < 0.3, "least squares {ls:.3}°");
    assert!(robust <= 3.5 && robust < ls, "robust {robust:.3}°");
}

#[test]
fn bunny_with_highlights_robust_reaches_4_degrees() {
    let Some((ls, robust)) = bunny_errors("bunny_specular") else {
        return;
    };
    // Least squares: 18.47° with that repository's solver.
    assert!((ls - 18.47).abs() < 0.5, "least squares {ls:.3}°");
    assert!(robust <= 4.0, "robust {robust:.3}°");
}
