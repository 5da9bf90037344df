//! Public photometric-stereo benchmark objects loaded as captures with a mask and ground-truth
//! normals: DiLiGenT (Shi et al., "A Benchmark Dataset and Evaluation for Non-Lambertian and
//! Uncalibrated Photometric Stereo", CVPR 2016 / TPAMI 2019) and the synthetic bunny of
//! Matsushita's RobustPhotometricStereo (Ikehata et al. 2012, Wu et al. 2010 test data).
//!
//! Intensities: image k is divided channel-wise by its light's RGB intensity
//! (`light_intensities.txt`; the bunny's lights are of unit intensity), clamped at 0 and reduced
//! to grey by `0.2989 R + 0.587 G + 0.114 B` — the conversion with which least squares
//! reproduces DiLiGenT's published errors (4.17° ball, 8.41° cat). The capture's frames are that
//! grey, linear, as f32.
//!
//! Frames: both datasets store normals and light directions with x = image right, y = image up,
//! z = toward the camera, light directions from surface to light — the project's frame — so the
//! axis map [`DATASET_AXIS_SIGNS`] is the identity. It is applied explicitly to both, and the
//! end-to-end tests check it on the data (ground-truth normals point outward along the mask's
//! contour in this frame; each image is brightest on the side of the object facing its light).
//! Ground truth stored as MATLAB `(row, column, component)` arrays is read column-major.
//!
//! Neither dataset states a pixel size; captures use [`NOMINAL_PIXEL_SIZE_MM`], so heights
//! integrated from them are in units of pixels.

use std::path::Path;

use nalgebra::Vector3;
use rayon::prelude::*;

use crate::capture::{Capture, Frame, Manifest, ManifestFields, Samples};
use crate::color::Encoding;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::mean_angle_deg;
use crate::lights::LightModel;
use crate::solve::{solve, Solver};

pub mod matfile;
pub mod npy;

/// Sign of each axis of the datasets' frame in ours (x right, y up, z toward the camera).
pub const DATASET_AXIS_SIGNS: [f64; 3] = [1.0, 1.0, 1.0];

/// Pixel size given to benchmark captures, which state none (mm per pixel).
pub const NOMINAL_PIXEL_SIZE_MM: f64 = 1.0;

/// A benchmark object: its capture (distant lights, grey linear frames), mask and true normals.
#[derive(Debug, Clone)]
pub struct BenchmarkObject {
    /// The object's name (its folder).
    pub name: String,
    /// The images with their distant lights, as a capture.
    pub capture: Capture,
    /// Pixels of the object.
    pub mask: Grid<bool>,
    /// Unit normals in the project's frame; (0, 0, 0) outside the mask.
    pub normals: Grid<[f32; 3]>,
}

/// DiLiGenT's grey conversion (MATLAB's `rgb2gray` weights).
fn grey(rgb: [f64; 3]) -> f32 {
    (0.2989 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2]) as f32
}

fn to_our_frame(v: [f64; 3]) -> [f64; 3] {
    [
        v[0] * DATASET_AXIS_SIGNS[0],
        v[1] * DATASET_AXIS_SIGNS[1],
        v[2] * DATASET_AXIS_SIGNS[2],
    ]
}

fn format_error(path: &Path, message: impl Into<String>) -> Error {
    Error::Format {
        path: path.to_owned(),
        message: message.into(),
    }
}

/// Rows of whitespace-separated numbers, each of `columns` values.
fn read_table(path: &Path, columns: usize) -> Result<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty())
        .map(|(i, line)| {
            let values: Option<Vec<f64>> =
                line.split_whitespace().map(|v| v.parse().ok()).collect();
            values.filter(|v| v.len() == columns).ok_or_else(|| {
                format_error(
                    path,
                    format!("line {}: expected {columns} numbers, found `{line}`", i + 1),
                )
            })
        })
        .collect()
}

/// A mask image: nonzero pixels (of its first channel) are inside.
fn read_mask(path: &Path) -> Result<Grid<bool>> {
    let frame = Frame::read(path)?;
    let inside: Vec<bool> = match &frame.samples {
        Samples::U8(s) => s.iter().step_by(frame.channels).map(|&v| v > 0).collect(),
        Samples::U16(s) => s.iter().step_by(frame.channels).map(|&v| v > 0).collect(),
        Samples::F32(s) => s.iter().step_by(frame.channels).map(|&v| v > 0.0).collect(),
    };
    Ok(Grid::from_vec(frame.width, frame.height, inside).expect("sized"))
}

/// Unit directions in our frame, each checked to be of unit length.
fn light_directions(path: &Path, rows: Vec<Vec<f64>>) -> Result<Vec<[f64; 3]>> {
    rows.iter()
        .enumerate()
        .map(|(i, row)| {
            let v = Vector3::new(row[0], row[1], row[2]);
            if (v.norm() - 1.0).abs() > 0.01 {
                return Err(format_error(
                    path,
                    format!(
                        "light {}: direction of length {:.4}, expected unit",
                        i + 1,
                        v.norm()
                    ),
                ));
            }
            Ok(to_our_frame((v / v.norm()).into()))
        })
        .collect()
}

fn distant_capture(
    names: Vec<String>,
    directions: Vec<[f64; 3]>,
    frames: Vec<Frame>,
) -> Result<Capture> {
    let manifest = Manifest::new(
        Path::new("benchmark lights"),
        ManifestFields {
            pixel_size_mm: NOMINAL_PIXEL_SIZE_MM,
            encoding: Encoding::Linear,
            lights: LightModel::Distant {
                directions: directions.into_iter().map(Vector3::from).collect(),
            },
            images: names,
            dark: None,
            flat_field: None,
        },
    )?;
    Capture::new(manifest, frames, None)
}

fn check_size(
    path: &Path,
    what: &str,
    size: (usize, usize),
    expected: (usize, usize),
) -> Result<()> {
    if size == expected {
        Ok(())
    } else {
        Err(format_error(
            path,
            format!(
                "{what} is {}×{} pixels, but the images are {}×{}",
                size.0, size.1, expected.0, expected.1
            ),
        ))
    }
}

/// Loads a DiLiGenT object folder (`filenames.txt`, `light_directions.txt`,
/// `light_intensities.txt`, the 16-bit PNGs, `mask.png`, `Normal_gt.mat`).
pub fn load_diligent(dir: &Path) -> Result<BenchmarkObject> {
    let names_path = dir.join("filenames.txt");
    let names: Vec<String> = std::fs::read_to_string(&names_path)
        .map_err(|e| Error::io(&names_path, e))?
        .lines()
        .map(|l| l.trim().to_string())
        .filter(|l| !l.is_empty())
        .collect();
    let directions_path = dir.join("light_directions.txt");
    let directions = light_directions(&directions_path, read_table(&directions_path, 3)?)?;
    let intensities_path = dir.join("light_intensities.txt");
    let intensities = read_table(&intensities_path, 3)?;
    for (path, count) in [
        (&directions_path, directions.len()),
        (&intensities_path, intensities.len()),
    ] {
        if count != names.len() {
            return Err(format_error(
                path,
                format!(
                    "has {count} rows for the {} images of filenames.txt",
                    names.len()
                ),
            ));
        }
    }
    if let Some(i) = intensities.iter().position(|r| r.iter().any(|&v| v <= 0.0)) {
        return Err(format_error(
            &intensities_path,
            format!("line {}: intensities must be positive", i + 1),
        ));
    }
    let frames = names
        .par_iter()
        .zip(&intensities)
        .map(|(name, intensity)| {
            let path = dir.join(name);
            let frame = Frame::read(&path)?;
            let samples = match (&frame.samples, frame.channels) {
                (Samples::U16(s), 3) => s,
                _ => {
                    return Err(Error::Image {
                        path,
                        message: "expected a 16-bit RGB PNG (DiLiGenT's format)".into(),
                    })
                }
            };
            let grey_values = samples
                .chunks_exact(3)
                .map(|p| {
                    let channel = |c: usize| (p[c] as f64 / 65535.0 / intensity[c]).max(0.0);
                    grey([channel(0), channel(1), channel(2)])
                })
                .collect();
            Ok(Frame {
                width: frame.width,
                height: frame.height,
                channels: 1,
                samples: Samples::F32(grey_values),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let capture = distant_capture(names, directions, frames)?;
    let size = (capture.width(), capture.height());
    let mask_path = dir.join("mask.png");
    let mask = read_mask(&mask_path)?;
    check_size(&mask_path, "the mask", (mask.width(), mask.height()), size)?;
    let truth_path = dir.join("Normal_gt.mat");
    let truth = matfile::read_array(
        &truth_path,
        "Normal_gt",
        &[Some(size.1), Some(size.0), Some(3)],
    )?;
    let normals = Grid::from_fn(size.0, size.1, |col, row| {
        let n = to_our_frame([0, 1, 2].map(|c| truth.at(&[row, col, c])));
        n.map(|v| v as f32)
    });
    Ok(BenchmarkObject {
        name: object_name(dir),
        capture,
        mask,
        normals,
    })
}

fn object_name(dir: &Path) -> String {
    dir.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| dir.display().to_string())
}

/// Loads an unpacked bunny variant folder (`image000.npy` …, float64 `H × W × 3` radiance)
/// with the lights (`lights.npy`, `K × 3`), ground truth (`gt_normal.npy`, `H × W × 3`) and
/// `mask.png` of `data_dir`.
pub fn load_bunny(images_dir: &Path, data_dir: &Path) -> Result<BenchmarkObject> {
    let lights_path = data_dir.join("lights.npy");
    let lights = npy::read(&lights_path)?;
    if lights.shape.len() != 2 || lights.shape[1] != 3 {
        return Err(format_error(
            &lights_path,
            format!("has shape {:?}, expected (K, 3)", lights.shape),
        ));
    }
    let rows = lights.values.chunks_exact(3).map(<[f64]>::to_vec).collect();
    let directions = light_directions(&lights_path, rows)?;
    let names: Vec<String> = (0..directions.len())
        .map(|k| format!("image{k:03}.npy"))
        .collect();
    let frames = names
        .par_iter()
        .map(|name| {
            let path = images_dir.join(name);
            let image = npy::read(&path)?;
            let [h, w, 3] = image.shape[..] else {
                return Err(format_error(
                    &path,
                    format!("has shape {:?}, expected (H, W, 3)", image.shape),
                ));
            };
            let grey_values = image
                .values
                .chunks_exact(3)
                .map(|p| grey([p[0].max(0.0), p[1].max(0.0), p[2].max(0.0)]))
                .collect();
            Ok(Frame {
                width: w,
                height: h,
                channels: 1,
                samples: Samples::F32(grey_values),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let capture = distant_capture(names, directions, frames)?;
    let size = (capture.width(), capture.height());
    let mask_path = data_dir.join("mask.png");
    let mask = read_mask(&mask_path)?;
    check_size(&mask_path, "the mask", (mask.width(), mask.height()), size)?;
    let truth_path = data_dir.join("gt_normal.npy");
    let truth = npy::read(&truth_path)?;
    if truth.shape != [size.1, size.0, 3] {
        return Err(format_error(
            &truth_path,
            format!(
                "has shape {:?}, expected ({}, {}, 3)",
                truth.shape, size.1, size.0
            ),
        ));
    }
    let normals = Grid::from_vec(
        size.0,
        size.1,
        truth
            .values
            .chunks_exact(3)
            .map(|n| to_our_frame([n[0], n[1], n[2]]).map(|v| v as f32))
            .collect(),
    )
    .expect("sized");
    Ok(BenchmarkObject {
        name: object_name(images_dir),
        capture,
        mask,
        normals,
    })
}

/// Indices of the `count` lights that best imitate a ring: for azimuths `360°·j/count`
/// (counter-clockwise from +x) at the median polar angle of all lights, the light of largest
/// cosine to each such direction (each light used once).
pub fn ring_like_subset(directions: &[[f64; 3]], count: usize) -> Vec<usize> {
    let mut polar: Vec<f64> = directions
        .iter()
        .map(|d| d[2].clamp(-1.0, 1.0).acos())
        .collect();
    polar.sort_by(f64::total_cmp);
    let theta = polar[polar.len() / 2];
    let mut chosen: Vec<usize> = Vec::with_capacity(count);
    for j in 0..count {
        let azimuth = std::f64::consts::TAU * j as f64 / count as f64;
        let target = [
            theta.sin() * azimuth.cos(),
            theta.sin() * azimuth.sin(),
            theta.cos(),
        ];
        let best = (0..directions.len())
            .filter(|k| !chosen.contains(k))
            .max_by(|&a, &b| {
                let dot = |k: usize| (0..3).map(|c| directions[k][c] * target[c]).sum::<f64>();
                dot(a).total_cmp(&dot(b))
            })
            .expect("more lights than the subset");
        chosen.push(best);
    }
    chosen
}

impl BenchmarkObject {
    /// The light directions of the capture (our frame).
    pub fn directions(&self) -> Vec<[f64; 3]> {
        match &self.capture.manifest().lights {
            LightModel::Distant { directions } => directions.iter().map(|d| (*d).into()).collect(),
            _ => unreachable!("benchmark captures have distant lights"),
        }
    }

    /// The same object seen under the lights `indices` only.
    pub fn with_lights(&self, indices: &[usize]) -> Result<BenchmarkObject> {
        let names = &self.capture.manifest().images;
        let directions = self.directions();
        let capture = distant_capture(
            indices.iter().map(|&k| names[k].clone()).collect(),
            indices.iter().map(|&k| directions[k]).collect(),
            indices
                .iter()
                .map(|&k| self.capture.frames()[k].clone())
                .collect(),
        )?;
        Ok(BenchmarkObject {
            capture,
            ..self.clone()
        })
    }

    /// Mean angle in degrees between `estimate` and the true normals over the mask.
    pub fn mean_angular_error_deg(&self, estimate: &Grid<[f32; 3]>) -> f64 {
        mean_angle_deg(estimate, &self.normals, Some(&self.mask))
    }
}

/// One solver's result on one light set of a benchmark object.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// The object's name.
    pub object: String,
    /// Number of lights used.
    pub lights: usize,
    /// The solver measured.
    pub solver: Solver,
    /// Mean angle between estimated and true normals over the mask, degrees.
    pub mean_angular_error_deg: f64,
    /// Fastest of the repeated solves, ms.
    pub solve_ms: f64,
}

/// Solves `object` with every solver ([`Solver::all`], baseline first) over its mask, with all
/// its lights and, if `ring_lights > 0`, with the [`ring_like_subset`] of that many; each solve
/// is repeated `repeat` times and the fastest time kept.
pub fn evaluate(
    object: &BenchmarkObject,
    ring_lights: usize,
    repeat: usize,
) -> Result<Vec<Measurement>> {
    let mut sets = vec![object.clone()];
    if ring_lights > 0 {
        let available = object.directions().len();
        if ring_lights > available {
            return Err(Error::parameter(
                "ring lights",
                format!(
                    "{ring_lights} asked for, but {} has only {available} lights",
                    object.name
                ),
            ));
        }
        sets.push(object.with_lights(&ring_like_subset(&object.directions(), ring_lights))?);
    }
    let mut measurements = Vec::new();
    for set in &sets {
        for solver in Solver::all() {
            let mut solve_ms = f64::INFINITY;
            let mut solution = None;
            for _ in 0..repeat.max(1) {
                let start = std::time::Instant::now();
                solution = Some(solve(&set.capture, solver, Some(&set.mask))?);
                solve_ms = solve_ms.min(start.elapsed().as_secs_f64() * 1e3);
            }
            let normals = &solution.expect("solved at least once").normals;
            measurements.push(Measurement {
                object: set.name.clone(),
                lights: set.capture.frames().len(),
                solver,
                mean_angular_error_deg: set.mean_angular_error_deg(normals),
                solve_ms,
            });
        }
    }
    Ok(measurements)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_subset_takes_one_light_per_octant_near_the_median_elevation() {
        // A 5 × 16 grid of directions: polar angles 10°…50°, azimuths every 22.5°.
        let directions: Vec<[f64; 3]> = (0..5)
            .flat_map(|i| {
                (0..16).map(move |j| {
                    let (theta, phi) = (
                        (10.0 + 10.0 * i as f64).to_radians(),
                        (22.5 * j as f64).to_radians(),
                    );
                    [
                        theta.sin() * phi.cos(),
                        theta.sin() * phi.sin(),
                        theta.cos(),
                    ]
                })
            })
            .collect();
        let subset = ring_like_subset(&directions, 8);
        // Median polar angle 30° is row 2; azimuth 45°·j is column 2j.
        assert_eq!(subset, (0..8).map(|j| 2 * 16 + 2 * j).collect::<Vec<_>>());
    }
}
