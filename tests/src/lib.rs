//! Shared helpers of the end-to-end tests: error measures against ground truth, and the
//! locations of the shipped samples and of the optional reference data in `../shared/`.

use std::path::{Path, PathBuf};

use microtexture::heightfield::HeightField;
use microtexture::Grid;

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace")
        .to_owned()
}

/// `../shared/` beside the workspace, if present (reference data never copied into the repo).
pub fn shared_data() -> Option<PathBuf> {
    let dir = workspace().parent()?.join("shared");
    dir.join("README.md").is_file().then_some(dir)
}

/// Mean angle in degrees between corresponding unit vectors, ignoring `border` pixels on each
/// side (where finite differences and boundaries are least defined).
pub fn mean_angular_error_deg(
    estimate: &Grid<[f32; 3]>,
    truth: &Grid<[f32; 3]>,
    border: usize,
) -> f64 {
    assert_eq!(
        (estimate.width(), estimate.height()),
        (truth.width(), truth.height())
    );
    let (mut sum, mut count) = (0.0, 0usize);
    for row in border..truth.height() - border {
        for col in border..truth.width() - border {
            let (a, b) = (estimate.get(col, row), truth.get(col, row));
            let (a, b) = (a.map(|v| v as f64), b.map(|v| v as f64));
            let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
            let cross = [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ];
            // atan2 of |a×b| and a·b stays accurate for tiny angles, unlike acos of the dot.
            let sin = (cross[0].powi(2) + cross[1].powi(2) + cross[2].powi(2)).sqrt();
            sum += sin.atan2(dot).to_degrees();
            count += 1;
        }
    }
    sum / count as f64
}

/// `(rmse, truth_rms)` in mm of two height fields after removing each one's least-squares
/// plane: integration recovers height only up to a constant, and tilt is not texture.
pub fn height_error_after_plane(estimate: &HeightField, truth: &HeightField) -> (f64, f64) {
    let (mut e, mut t) = (estimate.clone(), truth.clone());
    e.remove_plane();
    t.remove_plane();
    let n = t.heights_mm.as_slice().len() as f64;
    let rmse = (e
        .heights_mm
        .as_slice()
        .iter()
        .zip(t.heights_mm.as_slice())
        .map(|(a, b)| (*a as f64 - *b as f64).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    (rmse, t.rms_mm())
}

/// The shipped sample capture.
pub fn twill_sample() -> PathBuf {
    workspace().join("samples/twill")
}

/// Copies the shipped sample's files (not the `ground_truth/` a regenerated sample also holds)
/// into the folder `to`, created if needed, so that a test can break the copy.
pub fn copy_twill_sample(to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(twill_sample()).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() {
            std::fs::copy(&path, to.join(path.file_name().unwrap())).unwrap();
        }
    }
}

/// `python3` with numpy and scipy, if available (the independent oracle of some tests).
pub fn python_with_scipy() -> Option<&'static str> {
    let ok = std::process::Command::new("python3")
        .args(["-c", "import numpy, scipy"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    ok.then_some("python3")
}

pub mod patches;
