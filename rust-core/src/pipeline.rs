//! The reconstruction chain — photometric stereo ([`crate::solve`]), the per-pixel reflectance
//! fit ([`crate::reflectance`], when [`ReconstructOptions::reflectance`] asks for it: the
//! texture's specular maps, and its albedo the fitted diffuse colour where a lobe was found), integration ([`crate::integrate`]), optional
//! form and L-filter removal from the height — with per-stage
//! timings, progress reporting and cancellation between stages. Its result is a
//! [`Texture`] plus the [`Diagnostics`] only a reconstruction has.
//!
//! **Form and L-filter** ([`ReconstructOptions::form`], [`ReconstructOptions::l_filter_mm`]):
//! the F-operator and the ISO 16610-61 Gaussian L-filter of the analysis — the same functions,
//! [`filter::remove_form`] then [`filter::apply_gaussian_filters`], in the analysis' order —
//! applied to the integrated height before it is stored, so that a bow or tilt the
//! integration left (glossy materials, a sample not flat on the stage) is not in
//! `height.tiff` and the meshes. The default removes neither (the height keeps the
//! integration's zero mean), as before these options; the analysis' own default F-operator is
//! the plane, which it applies to whatever height it is given. The normals and the albedo are
//! left as solved: only the height is levelled.

use std::path::Path;

use serde_json::json;

use crate::analysis::filter::{self, AppliedFilters, Form};
use crate::budget::Estimate;
use crate::capture::Capture;
use crate::characteristics::{
    self, CharacterizationSummary, InstrumentLimits, CHARACTERIZATION_FILE,
};
use crate::color::Encoding;
use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::heightfield::HeightField;
use crate::integrate::{integrate_with_confidence, Integration};
use crate::lights::LightModel;
use crate::plausibility::{self, Plausibility};
use crate::progress::{Progress, Timings};
use crate::reflectance::{self, FitSummary};
use crate::solve::{solve, Solver};
use crate::texture::{Provenance, Texture};

/// Choices of a reconstruction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReconstructOptions {
    /// Photometric-stereo estimator (default: least squares).
    pub solver: Solver,
    /// Integrator; [`Integration::WeightedPoisson`] weights by the solve's confidence.
    pub integration: Integration,
    /// The F-operator applied to the height (default [`Form::None`]: only the integration's
    /// zero mean; module doc).
    pub form: Form,
    /// L-filter nesting index λc, mm: wavelengths longer than this are removed from the height
    /// after the form (ISO 16610-61 Gaussian, 50 % transmission at λc; default none).
    pub l_filter_mm: Option<f64>,
    /// Fit the per-pixel specular maps after the solve ([`crate::reflectance::fit`]; default
    /// off: the fit takes 10–20 times the default solve at 640 × 480 × 8, so a reconstruction
    /// pays for it only when its maps are wanted).
    pub reflectance: bool,
}

impl Default for ReconstructOptions {
    fn default() -> ReconstructOptions {
        ReconstructOptions {
            solver: Solver::default(),
            integration: Integration::default(),
            form: Form::None,
            l_filter_mm: None,
            reflectance: false,
        }
    }
}

impl ReconstructOptions {
    /// The form and L-filter applied to the height, as the analysis records its own
    /// (`report.json` `height_filters`).
    pub fn height_filters(&self) -> AppliedFilters {
        AppliedFilters {
            form: self.form,
            s_filter_mm: None,
            l_filter_mm: self.l_filter_mm,
            iso_nesting: false,
            note: None,
        }
    }

    /// Refuses a polynomial degree or nesting index the analysis would refuse for a `size`
    /// field of `pixel_size_mm` pixels, naming the field: what a caller can check before
    /// decoding anything, from the images' headers.
    pub fn check(&self, pixel_size_mm: f64, size: (usize, usize)) -> Result<()> {
        filter::check_form(self.form)?;
        if let Some(lambda) = self.l_filter_mm {
            filter::check_nesting_index(
                "l_filter_mm",
                lambda,
                (pixel_size_mm, pixel_size_mm),
                size,
            )?;
        }
        Ok(())
    }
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
    /// The Blinn–Phong lobe `--solver auto` found shared by the near-grey pixels, if any.
    pub shared_lobe: Option<crate::solve::SharedLobe>,
    /// The shading offset the Lambertian fits used, if the lights identified one
    /// ([`crate::solve::ShadingOffset`]).
    pub shading_offset: Option<crate::solve::ShadingOffset>,
    /// What the reflectance fit found of the capture as a whole, when it ran.
    pub reflectance: Option<FitSummary>,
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
    /// The measurement noise and the waveband in which the heights are trustworthy
    /// ([`crate::characteristics`]): from the capture folder's `characterization.json` when it
    /// describes this grid, else the model.
    pub instrument: InstrumentLimits,
}

/// Bytes per pixel of the solve's maps: normals and albedo (3 × f32 each), residual and
/// confidence (f32), observations kept (u16), the model code (u8).
pub const SOLUTION_BYTES_PER_PIXEL: f64 = 35.0;

/// Peak bytes per pixel each integrator adds beside the solve's maps (its slopes, weights,
/// iterates and the height it returns), measured from 1 to 64 Mpx.
pub fn integration_bytes_per_pixel(integration: Integration) -> f64 {
    match integration {
        Integration::Poisson => 18.0,
        Integration::WeightedPoisson => 110.0,
        Integration::FrankotChellappa => 56.0,
        Integration::Bilateral => 140.0,
    }
}

/// Peak bytes per pixel of the form removal and L-filter of the height beside the solve's maps
/// (f64 copies, the filter's row and column passes).
pub const LEVEL_BYTES_PER_PIXEL: f64 = 48.0;

/// The peak memory [`reconstruct`] adds to its capture — `size` images of `lights` lights —
/// with `options`, its result (texture and diagnostics) included ([`crate::budget`]): the
/// solve's maps and every thread's solver work space
/// ([`crate::solve::work_space_bytes`]), then the integrator's buffers or the form's, whichever
/// is larger, and the reflectance fit's maps when it is asked for. The one place that says what a
/// reconstruction needs; a stage whose buffers
/// change changes its number here.
pub fn reconstruction_memory(
    size: (usize, usize),
    lights: usize,
    options: &ReconstructOptions,
) -> Estimate {
    let pixels = size.0.saturating_mul(size.1);
    let work =
        crate::solve::work_space_bytes(lights).saturating_mul(crate::budget::threads() as u64 + 1);
    let after_solve = integration_bytes_per_pixel(options.integration).max(
        if options.form != Form::None || options.l_filter_mm.is_some() {
            LEVEL_BYTES_PER_PIXEL
        } else {
            0.0
        },
    );
    let reflectance = if options.reflectance {
        REFLECTANCE_BYTES_PER_PIXEL
    } else {
        0.0
    };
    Estimate::new(
        format!("reconstructing {lights} images of {}×{} px", size.0, size.1),
        crate::budget::bytes(pixels, SOLUTION_BYTES_PER_PIXEL + after_solve + reflectance)
            .saturating_add(work),
    )
}

/// What the reflectance fit adds per pixel at its peak, bytes: its per-pixel fits (40), the
/// confidences and flags (6), the chosen lobes (8), the refitted and the final colours (24) and
/// the maps (`F₀`, roughness, confidence: 12), rounded up.
pub const REFLECTANCE_BYTES_PER_PIXEL: f64 = 96.0;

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
    options.check(
        capture.manifest().pixel_size_mm,
        (capture.width(), capture.height()),
    )?;
    let estimate = reconstruction_memory(
        (capture.width(), capture.height()),
        capture.frames().len(),
        options,
    );
    crate::budget::admit(&estimate)?;
    // Refused by the system (no overcommit, a full machine) before the work, not mid-way.
    crate::error::reserve_working_memory("the reconstruction", estimate.bytes as usize)?;
    stage(0.0, "solve")?;
    let mut solution = timings.time("solve", || solve(capture, options.solver, None))?;
    let plausibility = timings.time("plausibility", || {
        plausibility::check(capture, &solution.normals, &mut solution.confidence)
    });
    plausibility.refuse_if_mostly_implausible(capture.source().unwrap_or(Path::new("capture")))?;
    let fitted = if options.reflectance {
        stage(0.4, "reflectance")?;
        Some(timings.time("reflectance", || reflectance::fit(capture, &solution))?)
    } else {
        None
    };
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
    let mut height = HeightField::square(heights_mm, pixel_size_mm);
    if options.form != Form::None || options.l_filter_mm.is_some() {
        timings.time("form", || level(&mut height, options))?;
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
            "form": options.form.name(),
            "l_filter_mm": options.l_filter_mm,
            "reflectance": options.reflectance,
        }),
    };
    let instrument = instrument_limits(capture, &solution.residual, &solution.albedo);
    let (albedo, maps, summary) = match fitted {
        Some(fitted) => (
            fitted.albedo,
            Some(fitted.reflectance),
            Some(fitted.summary),
        ),
        None => (solution.albedo, None, None),
    };
    Ok(Reconstruction {
        texture: Texture::new(height, solution.normals, albedo, provenance)?
            .with_reflectance(maps)?,
        diagnostics: Diagnostics {
            residual: solution.residual,
            kept: solution.kept,
            confidence: solution.confidence,
            model: solution.model,
            shared_lobe: solution.shared_lobe,
            shading_offset: solution.shading_offset,
            reflectance: summary,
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
            instrument,
        },
        timings,
    })
}

/// The limits of a reconstruction of `capture` (its folder's `characterization.json` if any and
/// readable, else the model with the reason; the model's noise from the fit `residual` and the
/// mean grey of `albedo`).
fn instrument_limits(
    capture: &Capture,
    residual: &Grid<f32>,
    albedo: &Grid<[f32; 3]>,
) -> InstrumentLimits {
    let manifest = capture.manifest();
    let size = (capture.width(), capture.height());
    let grey = albedo
        .as_slice()
        .iter()
        .map(|&c| crate::color::luminance(c) as f64)
        .sum::<f64>()
        / albedo.as_slice().len().max(1) as f64;
    let noise = characteristics::model_noise_mm(
        residual,
        manifest.lights.len(),
        grey,
        &manifest.lights,
        manifest.pixel_size_mm,
    );
    let folder = capture.source().map(|s| {
        if s.is_dir() {
            s
        } else {
            s.parent().unwrap_or(s)
        }
    });
    let file = folder
        .map(|f| f.join(CHARACTERIZATION_FILE))
        .filter(|f| f.is_file());
    match file.map(|f| CharacterizationSummary::read(&f)) {
        Some(Ok(found)) => {
            characteristics::limits(Some(&found), manifest.pixel_size_mm, size, noise)
        }
        Some(Err(error)) => characteristics::model_limits(
            manifest.pixel_size_mm,
            size,
            noise,
            format!("the characterization could not be read: {error}"),
        ),
        None => characteristics::limits(None, manifest.pixel_size_mm, size, noise),
    }
}

/// Removes `options.form`, then the wavelengths beyond `options.l_filter_mm`, from `height`
/// (module doc).
fn level(height: &mut HeightField, options: &ReconstructOptions) -> Result<()> {
    let size = (height.width(), height.height());
    let z = filter::remove_form(height, options.form)?;
    let z = filter::apply_gaussian_filters(z, size, height.spacing_mm(), None, options.l_filter_mm);
    height.heights_mm = Grid::from_vec(size.0, size.1, z.into_iter().map(|v| v as f32).collect())
        .expect("one height per pixel");
    Ok(())
}
