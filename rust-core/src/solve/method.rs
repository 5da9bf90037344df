//! The seam every solver implements ([`Method`]): what it estimates from the whole capture
//! before the per-pixel pass, the work space it keeps per thread, and how it solves one
//! prepared block of pixels ([`super::block`]). A solver is a file with a `Method` and one line
//! of [`super::registry`]; the engine ([`super::engine`]) runs it over the rows, the same for
//! every solver.

use crate::capture::Capture;
use crate::grid::Grid;

use super::block::BlockWork;
use super::lighting::Lighting;
use super::model::PixelModel;
use super::offset::ShadingOffset;
use super::shared_lobe::{LobeSample, SharedLobe};

/// A photometric-stereo estimator.
pub(crate) trait Method: Sync + 'static {
    /// The model reported for pixels it does not solve (outside the mask).
    const UNSOLVED: PixelModel;

    /// Its per-thread work space beside the shared [`BlockWork`], for `pass`, with the
    /// illuminant's unit colour.
    type Work: Send;

    /// A fresh work space for `pass`.
    fn work(&self, illuminant: [f32; 3], pass: &Pass) -> Self::Work;

    /// The capture-wide estimates the per-pixel pass needs (none by default).
    fn estimate(&self, run: &Run<'_>) -> Estimates {
        let _ = run;
        Estimates::default()
    }

    /// Solves the prepared block in `block`: sets `g`, the weights and `models` of every pixel.
    /// The engine then fits the outputs from them ([`BlockWork::fit_block`]).
    fn solve_block(&self, block: &mut BlockWork, work: &mut Self::Work, lighting: &Lighting);

    /// The observations a [`Pass::SampleLobe`] pass collected in `work` (none by default).
    fn take_lobe_samples(&self, work: &mut Self::Work) -> Vec<LobeSample> {
        let _ = work;
        Vec::new()
    }
}

/// What a pass over the rows does besides solving.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Pass {
    /// Collect the sampled pixels' shading offsets ([`super::offset`]), solving without one.
    SampleOffset,
    /// Collect the sampled pixels' observations for a shared lobe ([`super::shared_lobe`])
    /// instead of fitting lobes, with this shading offset.
    SampleLobe(f32),
    /// Fit, with the shared lobe if there is one and this shading offset.
    Fit(Option<SharedLobe>, f32),
}

/// What a solver estimates from the whole capture before its per-pixel pass.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Estimates {
    /// The shading offset ([`super::offset`]), where the lights identify one.
    pub(crate) shading_offset: Option<ShadingOffset>,
    /// The lobe shared by the capture's pixels ([`super::shared_lobe`]), where one is found.
    pub(crate) shared_lobe: Option<SharedLobe>,
}

/// Which compilation of the block kernel to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Kernel {
    /// AVX2 where the CPU has it, else the baseline.
    Fastest,
    /// The baseline (SSE2 on x86-64); tests compare it with the fastest.
    #[cfg_attr(not(test), allow(dead_code))]
    Baseline,
}

/// One solve of one capture, for the sampling passes of [`Method::estimate`].
pub(crate) struct Run<'a> {
    pub(super) capture: &'a Capture,
    pub(super) mask: Option<&'a Grid<bool>>,
    pub(super) kernel: Kernel,
}
