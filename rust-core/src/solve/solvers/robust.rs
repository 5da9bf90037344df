//! The `robust` solver: per pixel, shadows and highlights rejected by iteratively reweighted
//! least squares, then least squares on the observations that remain ([`crate::solve`]'s robust
//! kernel, whose module doc states the method), with the capture's shading offset where the
//! lights identify one ([`crate::solve`]'s offset estimate, from the `auto` solver's fits of
//! sampled rows).

use super::auto::Auto;
use crate::solve::block::BlockWork;
use crate::solve::lighting::Lighting;
use crate::solve::method::{Estimates, Method, Pass, Run};
use crate::solve::model::PixelModel;

/// The robust solver (see the module doc), with the capture's shading offset where the lights identify
/// one.
pub(crate) struct Robust;

impl Method for Robust {
    const UNSOLVED: PixelModel = PixelModel::Robust;
    type Work = ();

    fn work(&self, _: [f32; 3], _: &Pass) {}

    fn estimate(&self, run: &Run<'_>) -> Estimates {
        Estimates {
            shading_offset: run.shading_offset(&Auto),
            shared_lobe: None,
        }
    }

    #[inline(always)]
    fn solve_block(&self, block: &mut BlockWork, _: &mut (), _: &Lighting) {
        block.solve_robust();
        block.models[..block.width].fill(PixelModel::Robust as u8);
    }
}
