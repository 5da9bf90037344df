//! How a solve runs: the capture-wide estimates of its [`Method`] first (sampling passes over
//! every few rows), then every row of the capture in parallel, each run of masked columns in
//! blocks of [`BLOCK`] pixels whose work space stays in the L1 cache ([`super::block`]).
//! Pixels outside the mask get the documented defaults. The result is the same on any number
//! of threads: rows are independent, and the sampling passes' samples are reduced in an order
//! that does not matter (medians, sums over sorted rows).

use std::ops::Range;

use rayon::prelude::*;

use crate::capture::Capture;
use crate::grid::Grid;
use crate::lights::LightModel;
use crate::memory::{initialise, Unfilled};

use super::block::{BlockOutput, BlockWork, BLOCK};
use super::lighting::Lighting;
use super::method::{Kernel, Method, Pass, Run};
use super::solution::Solution;
use super::{dichromatic, offset, robust, shared_lobe, specular};

/// The runs of consecutive columns of `row` inside the mask.
pub(super) fn masked_runs(
    mask: Option<&Grid<bool>>,
    row: usize,
    width: usize,
) -> Vec<Range<usize>> {
    let Some(mask) = mask else {
        return std::iter::once(0..width).collect();
    };
    let mut runs = Vec::new();
    let mut start = None;
    for (col, &inside) in mask.row(row).iter().chain([&false]).enumerate() {
        match (inside, start) {
            (true, None) => start = Some(col),
            (false, Some(first)) => {
                runs.push(first..col);
                start = None;
            }
            _ => {}
        }
    }
    runs
}

fn solve_all<M: Method>(
    method: &M,
    capture: &Capture,
    mask: Option<&Grid<bool>>,
    kernel: Kernel,
) -> Solution {
    let run = Run {
        capture,
        mask,
        kernel,
    };
    let estimates = method.estimate(&run);
    let c = estimates.shading_offset.map_or(0.0, |o| o.offset);
    let pass = Pass::Fit(estimates.shared_lobe, c);
    let (mut solution, _) = solve_rows(method, capture, mask, kernel, pass);
    solution.shared_lobe = estimates.shared_lobe;
    solution.shading_offset = estimates.shading_offset;
    solution
}

impl Run<'_> {
    /// The capture's light model.
    pub(crate) fn lights(&self) -> &LightModel {
        &self.capture.manifest().lights
    }

    /// The pixels of every `step`th row inside the mask.
    fn sampled_rows(&self, step: usize) -> Grid<bool> {
        let mask = self.mask;
        Grid::from_fn(self.capture.width(), self.capture.height(), |col, row| {
            row % step == 0 && mask.is_none_or(|mask| *mask.get(col, row))
        })
    }

    /// The shading offset, estimated from `sampler`'s solve of every
    /// [`offset::sample_step`]th row (the observations' diffuse part), where the lights can
    /// identify one ([`offset`]).
    pub(crate) fn shading_offset<S: Method>(&self, sampler: &S) -> Option<offset::ShadingOffset> {
        if !offset::identifiable(self.lights(), &self.capture.plane()) {
            return None;
        }
        let rows = self.sampled_rows(offset::sample_step(self.capture.height()));
        let pass = Pass::SampleOffset;
        let (_, samples) = solve_rows(sampler, self.capture, Some(&rows), self.kernel, pass);
        offset::estimate(samples.offsets)
    }

    /// The observations `method` collects for the shared lobe from every
    /// [`specular::SAMPLE_STEP`]th row and column, with shading offset `offset`.
    pub(crate) fn lobe_samples<S: Method>(
        &self,
        method: &S,
        offset: f32,
    ) -> Vec<shared_lobe::LobeSample> {
        let rows = self.sampled_rows(specular::SAMPLE_STEP);
        let pass = Pass::SampleLobe(offset);
        let (_, samples) = solve_rows(method, self.capture, Some(&rows), self.kernel, pass);
        samples.lobe
    }
}

/// What the sampling passes collected.
#[derive(Default)]
pub(super) struct Samples {
    pub(super) lobe: Vec<shared_lobe::LobeSample>,
    pub(super) offsets: Vec<f32>,
}

fn solve_rows<M: Method>(
    method: &M,
    capture: &Capture,
    mask: Option<&Grid<bool>>,
    kernel: Kernel,
    pass: Pass,
) -> (Solution, Samples) {
    let (width, height) = (capture.width(), capture.height());
    let model = &capture.manifest().lights;
    let plane = capture.plane();
    let columns_mm: Vec<f32> = (0..width)
        .map(|col| plane.position_mm(col, 0).0 as f32)
        .collect();
    let lighting = Lighting::new(model);
    // Once per solve: every worker's work space gets a copy.
    let highlight_neighbours = robust::highlight_neighbours(&lighting.directions());
    let illuminant = dichromatic::illuminant_rgb(capture);
    let default_model = M::UNSOLVED as u8;

    let cells = width * height;
    // The row workers write every element, first the defaults of pixels outside the mask
    // (not filled here, serially).
    let mut normals = Unfilled::new(cells);
    let mut albedo = Unfilled::new(cells);
    let mut residual = Unfilled::new(cells);
    let mut kept = Unfilled::new(cells);
    let mut confidence = Unfilled::new(cells);
    let mut models = Unfilled::new(cells);
    let samples = std::sync::Mutex::new(Samples::default());
    // Rows in parallel; each run of masked columns in blocks whose work space stays in the L1
    // cache.
    normals
        .slots()
        .par_chunks_mut(width)
        .zip(albedo.slots().par_chunks_mut(width))
        .zip(residual.slots().par_chunks_mut(width))
        .zip(kept.slots().par_chunks_mut(width))
        .zip(confidence.slots().par_chunks_mut(width))
        .zip(models.slots().par_chunks_mut(width))
        .enumerate()
        .for_each_init(
            || {
                let mut block = BlockWork::new(&lighting, &highlight_neighbours, BLOCK.min(width));
                match pass {
                    Pass::SampleOffset => block.offset_sampling = true,
                    Pass::SampleLobe(offset) | Pass::Fit(_, offset) => block.offset = offset,
                }
                (block, method.work(illuminant, &pass))
            },
            |(work, own),
             (
                row,
                (((((normal_row, albedo_row), residual_row), kept_row), confidence_row), model_row),
            )| {
                let normal_row = initialise(normal_row, [0.0, 0.0, 1.0]);
                let albedo_row = initialise(albedo_row, [0.0; 3]);
                let residual_row = initialise(residual_row, 0.0);
                let kept_row = initialise(kept_row, 0);
                let confidence_row = initialise(confidence_row, 0.0);
                let model_row = initialise(model_row, default_model);
                let y_mm = plane.position_mm(0, row).1 as f32;
                for run in masked_runs(mask, row, width) {
                    for start in run.clone().step_by(BLOCK) {
                        let columns = start..(start + BLOCK).min(run.end);
                        capture.linear_rows(row, columns.clone(), work.loaded(columns.len()));
                        let out = BlockOutput {
                            normals: &mut normal_row[columns.clone()],
                            albedo: &mut albedo_row[columns.clone()],
                            residual: &mut residual_row[columns.clone()],
                            kept: &mut kept_row[columns.clone()],
                            confidence: &mut confidence_row[columns.clone()],
                            model: &mut model_row[columns.clone()],
                        };
                        work.process(
                            method,
                            own,
                            &lighting,
                            &columns_mm[columns],
                            y_mm,
                            out,
                            kernel,
                        );
                    }
                }
                let mut lobe = method.take_lobe_samples(own);
                if !(lobe.is_empty() && work.offset_samples.is_empty()) {
                    let mut all = samples
                        .lock()
                        .unwrap_or_else(|poisoned| poisoned.into_inner());
                    all.lobe.append(&mut lobe);
                    all.offsets.append(&mut work.offset_samples);
                }
            },
        );
    // SAFETY: the row workers initialised every row of every buffer.
    let (normals, albedo, residual, kept, confidence, models) = unsafe {
        (
            normals.assume_init(),
            albedo.assume_init(),
            residual.assume_init(),
            kept.assume_init(),
            confidence.assume_init(),
            models.assume_init(),
        )
    };
    let solution = Solution {
        normals: Grid::from_vec(width, height, normals).expect("sized"),
        albedo: Grid::from_vec(width, height, albedo).expect("sized"),
        residual: Grid::from_vec(width, height, residual).expect("sized"),
        kept: Grid::from_vec(width, height, kept).expect("sized"),
        confidence: Grid::from_vec(width, height, confidence).expect("sized"),
        model: Grid::from_vec(width, height, models).expect("sized"),
        shared_lobe: None,
        shading_offset: None,
    };
    let samples = samples
        .into_inner()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    (solution, samples)
}

impl BlockWork {
    /// Solves and fits the loaded block; `xs` are its columns' x positions in mm.
    #[allow(clippy::too_many_arguments)]
    fn process<M: Method>(
        &mut self,
        method: &M,
        own: &mut M::Work,
        lighting: &Lighting,
        xs: &[f32],
        y: f32,
        out: BlockOutput,
        kernel: Kernel,
    ) {
        #[cfg(target_arch = "x86_64")]
        if kernel == Kernel::Fastest && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the running CPU supports AVX2 (checked just above).
            return unsafe { self.process_avx2(method, own, lighting, xs, y, out) };
        }
        self.solve_and_fit(method, own, lighting, xs, y, out);
    }

    /// [`BlockWork::process`] compiled for AVX2: 8 lanes instead of SSE2's 4. The arithmetic is
    /// the same IEEE operations in the same order (no fused multiply-add), so both paths give
    /// bit-identical results.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn process_avx2<M: Method>(
        &mut self,
        method: &M,
        own: &mut M::Work,
        lighting: &Lighting,
        xs: &[f32],
        y: f32,
        out: BlockOutput,
    ) {
        self.solve_and_fit(method, own, lighting, xs, y, out);
    }

    /// Prepares the loaded block, lets `method` solve it, then fits the outputs.
    #[inline(always)]
    fn solve_and_fit<M: Method>(
        &mut self,
        method: &M,
        own: &mut M::Work,
        lighting: &Lighting,
        xs: &[f32],
        y: f32,
        out: BlockOutput,
    ) {
        self.prepare_block(lighting, xs, y);
        method.solve_block(self, own, lighting);
        out.model.copy_from_slice(&self.models[..self.width]);
        if self.offset_sampling {
            self.sample_offsets();
        }
        self.fit_block(out);
    }
}

/// A registered solver, whatever its work space: the object-safe face of [`Method`].
pub(crate) trait Entry: Sync {
    /// Solves `capture` inside `mask` with the given kernel.
    fn run(&self, capture: &Capture, mask: Option<&Grid<bool>>, kernel: Kernel) -> Solution;
}

impl<M: Method> Entry for M {
    fn run(&self, capture: &Capture, mask: Option<&Grid<bool>>, kernel: Kernel) -> Solution {
        solve_all(self, capture, mask, kernel)
    }
}
