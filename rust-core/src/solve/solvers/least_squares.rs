//! The least-squares solver (Woodham 1980): every observation of every pixel, no capture-wide
//! estimate — the baseline the others are measured against. Its kernel is the engine's own
//! ([`crate::solve::block::BlockWork::solve_least_squares`]).

use crate::solve::block::BlockWork;
use crate::solve::lighting::Lighting;
use crate::solve::method::{Method, Pass};
use crate::solve::model::PixelModel;

/// Least squares over all observations.
pub(crate) struct LeastSquares;

impl Method for LeastSquares {
    const UNSOLVED: PixelModel = PixelModel::LeastSquares;
    type Work = ();

    fn work(&self, _: [f32; 3], _: &Pass) {}

    #[inline(always)]
    fn solve_block(&self, block: &mut BlockWork, _: &mut (), lighting: &Lighting) {
        block.weights.fill(1.0);
        block.solve_least_squares(lighting);
        block.models[..block.width].fill(PixelModel::LeastSquares as u8);
    }
}
