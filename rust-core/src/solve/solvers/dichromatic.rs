//! The `dichromatic` solver: coloured pixels solved on the specular-free diffuse magnitude of
//! SUV colour space, near-grey ones robustly (the dichromatic kernel's module doc states the
//! method), with the capture's shading offset where the lights identify one.

use super::auto::Auto;
use crate::solve::block::BlockWork;
use crate::solve::dichromatic::ColourWork;
use crate::solve::lighting::Lighting;
use crate::solve::method::{Estimates, Method, Pass, Run};
use crate::solve::model::PixelModel;

/// The dichromatic solver (see the module doc), with the capture's shading offset where the lights
/// identify one.
pub(crate) struct Dichromatic;

impl Method for Dichromatic {
    const UNSOLVED: PixelModel = PixelModel::Robust;
    type Work = ColourWork;

    fn work(&self, illuminant: [f32; 3], _: &Pass) -> ColourWork {
        ColourWork::new(illuminant)
    }

    fn estimate(&self, run: &Run<'_>) -> Estimates {
        Estimates {
            shading_offset: run.shading_offset(&Auto),
            shared_lobe: None,
        }
    }

    #[inline(always)]
    fn solve_block(&self, block: &mut BlockWork, colour: &mut ColourWork, _: &Lighting) {
        block.solve_dichromatic(colour, None);
    }
}
