//! The reconstruction chain — photometric stereo ([`crate::solve`]), integration
//! ([`crate::integrate`]), optional plane removal ([`crate::heightfield`]) — with per-stage
//! timings, progress reporting and cancellation between stages. Its result is a
//! [`Texture`] plus the [`Diagnostics`] only a reconstruction has.

use std::path::Path;

use serde_json::json;

use crate::capture::Capture;
use crate::color::Encoding;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::HeightField;
use crate::integrate::{integrate_with_confidence, Integration};
use crate::lights::LightModel;
use crate::plausibility::{self, Plausibility};
use crate::progress::{Progress, Timings};
use crate::solve::{solve, Solver};
use crate::texture::{Provenance, Texture};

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

/// What a reconstruction knows beyond its texture: per-pixel fit quality and the capture it
/// was solved from.
#[derive(Debug, Clone)]
pub struct Diagnostics {
    /// RMS fit residual of the luminance over the kept observations, linear units.
    pub residual: Grid<f32>,
    /// Number of observations (lights) the fit kept.
    pub kept: Grid<u16>,
    /// Trust in each normal, 0..=1 ([`crate::solve::confidence`]).
    pub confidence: Grid<f32>,
    /// Which model solved each pixel ([`crate::solve::PixelModel`] codes).
    pub model: Grid<u8>,
    /// The capture's encoding, light model and dark frame, and its non-fatal findings.
    pub encoding: Encoding,
    /// The capture's light model.
    pub lights: LightModel,
    /// Whether a dark frame was subtracted.
    pub dark_frame: bool,
    /// Non-fatal findings about the capture (ignored manifest fields).
    pub warnings: Vec<String>,
    /// The choices it was made with.
    pub options: ReconstructOptions,
    /// Impossible observations and normals found (already folded into `confidence`).
    pub plausibility: Plausibility,
}

/// Peak working memory of a reconstruction per pixel, bytes (measured: 5 MP peaks near 700 MiB
/// with every output; the reconstruction alone stays below this).
const RECONSTRUCTION_BYTES_PER_PIXEL: usize = 160;

/// Everything a reconstruction computes.
#[derive(Debug, Clone)]
pub struct Reconstruction {
    /// The reconstructed surface.
    pub texture: Texture,
    /// The fit's per-pixel quality and the capture it came from.
    pub diagnostics: Diagnostics,
    /// Time per stage.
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
    // Solve outputs, slopes, the integrator's buffers and the texture: about 160 bytes a pixel.
    crate::error::reserve_working_memory(
        "the reconstruction",
        capture.width() * capture.height() * RECONSTRUCTION_BYTES_PER_PIXEL,
    )?;
    stage(0.0, "solve")?;
    let mut solution = timings.time("solve", || solve(capture, options.solver, None))?;
    let plausibility = timings.time("plausibility", || {
        plausibility::check(capture, &solution.normals, &mut solution.confidence)
    });
    plausibility.refuse_if_mostly_implausible(capture.source().unwrap_or(Path::new("capture")))?;
    stage(0.5, "integrate")?;
    let manifest = capture.manifest();
    let pixel_size_mm = manifest.pixel_size_mm;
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
    let provenance = Provenance {
        method: "reconstruct".into(),
        sources: capture
            .source()
            .map(ToOwned::to_owned)
            .into_iter()
            .collect(),
        parameters: json!({
            "solver": options.solver.as_str(),
            "integration": options.integration.as_str(),
            "plane_removed": options.remove_plane,
        }),
    };
    Ok(Reconstruction {
        texture: Texture::new(height, solution.normals, solution.albedo, provenance)?,
        diagnostics: Diagnostics {
            residual: solution.residual,
            kept: solution.kept,
            confidence: solution.confidence,
            model: solution.model,
            encoding: manifest.encoding,
            lights: manifest.lights.clone(),
            dark_frame: manifest.dark.is_some(),
            warnings: capture
                .warnings()
                .iter()
                .cloned()
                .chain(plausibility.warnings())
                .collect(),
            options: *options,
            plausibility,
        },
        timings,
    })
}
