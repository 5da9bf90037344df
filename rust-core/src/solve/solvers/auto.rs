//! The `auto` solver: per pixel what the data supports. Coloured pixels are solved on the
//! specular-free diffuse part of their colour (the dichromatic kernel), joined by a Blinn–Phong
//! lobe on the illuminant's colour axis where one is found; near-grey pixels by a Lambertian +
//! Blinn–Phong fit (the specular-lobe kernel). With near-field LEDs at one elevation, a lobe
//! shared by the capture is estimated first from every eighth row and column. The shading
//! offset is estimated before either, from this solver's fits of sampled rows (the robust and
//! dichromatic solvers use the same estimate).

use crate::solve::block::BlockWork;
use crate::solve::dichromatic::ColourWork;
use crate::solve::lighting::Lighting;
use crate::solve::method::{Estimates, Method, Pass, Run};
use crate::solve::model::PixelModel;
use crate::solve::shared_lobe::{self, LobeSample};
use crate::solve::specular::LobeWork;

/// Per pixel what the data supports (module doc).
pub(crate) struct Auto;

impl Method for Auto {
    const UNSOLVED: PixelModel = PixelModel::Robust;
    type Work = (ColourWork, LobeWork);

    fn work(&self, illuminant: [f32; 3], pass: &Pass) -> Self::Work {
        let mut lobes = LobeWork::default();
        match *pass {
            Pass::SampleOffset => {}
            Pass::SampleLobe(_) => lobes.sampling = true,
            Pass::Fit(shared, _) => lobes.shared = shared,
        }
        (ColourWork::new(illuminant), lobes)
    }

    fn estimate(&self, run: &Run<'_>) -> Estimates {
        let shading_offset = run.shading_offset(self);
        let offset = shading_offset.map_or(0.0, |o| o.offset);
        let shared_lobe = if shared_lobe::applies_to(run.lights()) {
            shared_lobe::estimate(&run.lobe_samples(self, offset))
        } else {
            None
        };
        Estimates {
            shading_offset,
            shared_lobe,
        }
    }

    #[inline(always)]
    fn solve_block(&self, block: &mut BlockWork, work: &mut Self::Work, _: &Lighting) {
        let (colour, lobes) = work;
        block.solve_dichromatic(colour, Some(lobes));
    }

    fn take_lobe_samples(&self, (_, lobes): &mut Self::Work) -> Vec<LobeSample> {
        std::mem::take(&mut lobes.samples)
    }
}
