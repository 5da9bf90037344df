//! The reconstruction chain — photometric stereo ([`crate::solve`]), integration
//! ([`crate::integrate`]), optional plane removal ([`crate::heightfield`]) — with per-stage
//! timings, progress reporting and cancellation between stages.

use std::time::Instant;

use crate::capture::Capture;
use crate::error::{Error, Result};
use crate::heightfield::HeightField;
use crate::integrate::{integrate_with_confidence, Integration};
use crate::solve::{solve, Solution, Solver};

/// Choices of a reconstruction.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReconstructOptions {
    /// Photometric-stereo estimator (default: least squares).
    pub solver: Solver,
    /// Integrator; [`Integration::WeightedPoisson`] weights by the solve's confidence.
    pub integration: Integration,
    /// Subtract the least-squares plane from the height (otherwise only the mean).
    pub remove_plane: bool,
}

/// Receives `(fraction done in 0..=1, stage name)` before each stage; returning `false` cancels.
pub trait Progress {
    fn report(&mut self, fraction: f64, stage: &str) -> bool;
}

impl<F: FnMut(f64, &str) -> bool> Progress for F {
    fn report(&mut self, fraction: f64, stage: &str) -> bool {
        self(fraction, stage)
    }
}

/// Ignores progress and never cancels.
pub struct NoProgress;

impl Progress for NoProgress {
    fn report(&mut self, _: f64, _: &str) -> bool {
        true
    }
}

/// Wall-clock time per stage, in milliseconds, in the order run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timings {
    pub stages: Vec<(&'static str, f64)>,
}

impl Timings {
    /// Runs `f`, recording its time under `stage`.
    pub fn time<T>(&mut self, stage: &'static str, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let result = f();
        self.stages
            .push((stage, start.elapsed().as_secs_f64() * 1e3));
        result
    }

    /// Milliseconds of `stage` (0 if it did not run).
    pub fn get(&self, stage: &str) -> f64 {
        self.stages
            .iter()
            .filter(|(s, _)| *s == stage)
            .map(|(_, t)| t)
            .sum()
    }

    pub fn total(&self) -> f64 {
        self.stages.iter().map(|(_, t)| t).sum()
    }
}

/// Everything a reconstruction computes.
#[derive(Debug, Clone)]
pub struct Reconstruction {
    pub solution: Solution,
    pub height: HeightField,
    pub options: ReconstructOptions,
    pub timings: Timings,
}

/// Solves and integrates `capture`.
pub fn reconstruct(
    capture: &Capture,
    options: &ReconstructOptions,
    progress: &mut dyn Progress,
) -> Result<Reconstruction> {
    let mut timings = Timings::default();
    let mut stage = |fraction: f64, name: &str| {
        if progress.report(fraction, name) {
            Ok(())
        } else {
            Err(Error::Cancelled)
        }
    };
    stage(0.0, "solve")?;
    let solution = timings.time("solve", || solve(capture, options.solver, None))?;
    stage(0.5, "integrate")?;
    let pixel_size_mm = capture.manifest().pixel_size_mm;
    let heights_mm = timings.time("integrate", || {
        integrate_with_confidence(
            &solution.normals,
            pixel_size_mm,
            options.integration,
            Some(&solution.confidence),
        )
    });
    let mut height = HeightField {
        heights_mm,
        pixel_size_mm,
    };
    if options.remove_plane {
        timings.time("remove_plane", || height.remove_plane());
    }
    stage(1.0, "done")?;
    Ok(Reconstruction {
        solution,
        height,
        options: *options,
        timings,
    })
}
