//! Seamless tiles: the periodic component of a texture's height and of each albedo channel
//! ([`crate::periodic`], Moisan 2011), which repeats without a jump across its borders while
//! keeping everything inside — optionally after cropping the texture to a whole number of its
//! structural periods, so a woven or knitted tile repeats the weave rather than only hiding the
//! seam.
//!
//! **Periods** ([`structural_periods`]): along x and along y separately, from the normalised
//! autocorrelation `ρ(t) = f_ACF(t)/f_ACF(0)` of the levelled height
//! ([`crate::analysis::spatial::Autocorrelation`], unbiased) at lags `(t, 0)` and `(0, t)`:
//! past the first zero crossing, the local maxima with `ρ ≥` [`STRUCTURE_THRESHOLD`] and lag at
//! most half the side are the candidate repeats; the period is the shortest candidate whose `ρ`
//! is within [`REPEAT_TOLERANCE`] of the best one (a 2/2 twill repeats after four yarns, not
//! after one), refined by a parabola through `ρ` at the neighbouring lags. No candidate: the
//! texture has no structure along that axis and is not cropped there. The crop is the
//! centred window of `round(n·P)` pixels, `n = ⌊side / P⌋`.

use serde_json::json;

use super::{check_source, provenance, Planes};
use crate::analysis::filter::{remove_form, Form};
use crate::analysis::spatial::Autocorrelation;
use crate::error::Result;
use crate::heightfield::Edges;
use crate::periodic::periodic_component;
use crate::texture::Texture;

/// Smallest normalised autocorrelation of a repeat.
pub const STRUCTURE_THRESHOLD: f64 = 0.3;

/// A repeat is as good as the best when its autocorrelation is within this of it.
pub const REPEAT_TOLERANCE: f64 = 0.1;

/// The structural periods of a texture along x and y, pixels (`None`: no repeat).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periods {
    /// Along x (columns), px.
    pub x_px: Option<f64>,
    /// Along y (rows), px.
    pub y_px: Option<f64>,
}

impl Periods {
    /// Whether the texture repeats along either axis: a structured texture.
    pub fn structured(&self) -> bool {
        self.x_px.is_some() || self.y_px.is_some()
    }
}

/// The structural periods of `texture` (module doc).
pub fn structural_periods(texture: &Texture) -> Result<Periods> {
    let (w, h) = texture.size();
    let z = remove_form(texture.height_field(), Form::Plane)?;
    let acf = Autocorrelation::new(&z, (w, h));
    let zero = acf.at(0, 0);
    if zero <= 0.0 {
        return Ok(Periods {
            x_px: None,
            y_px: None,
        });
    }
    let along_x: Vec<f64> = (0..=w / 2).map(|t| acf.at(t as i64, 0) / zero).collect();
    let along_y: Vec<f64> = (0..=h / 2).map(|t| acf.at(0, t as i64) / zero).collect();
    Ok(Periods {
        x_px: repeat_lag(&along_x),
        y_px: repeat_lag(&along_y),
    })
}

/// The period of a normalised autocorrelation sampled at lags 0, 1, … (module doc).
fn repeat_lag(rho: &[f64]) -> Option<f64> {
    let first_negative = rho.iter().position(|&r| r < 0.0)?;
    let maxima: Vec<usize> = (first_negative.max(1)..rho.len().saturating_sub(1))
        .filter(|&t| rho[t] >= rho[t - 1] && rho[t] > rho[t + 1] && rho[t] >= STRUCTURE_THRESHOLD)
        .collect();
    let best = maxima.iter().map(|&t| rho[t]).fold(f64::NAN, f64::max);
    let t = *maxima
        .iter()
        .find(|&&t| rho[t] >= best - REPEAT_TOLERANCE)?;
    let (a, b, c) = (rho[t - 1], rho[t], rho[t + 1]);
    let curvature = a - 2.0 * b + c;
    let offset = if curvature < 0.0 {
        (0.5 * (a - c) / curvature).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    Some(t as f64 + offset)
}

/// A seamless tile of `texture` (module doc); with `whole_periods`, cropped first to whole
/// structural periods. Also returns the periods found (both `None` without `whole_periods`).
pub fn seamless_tile(texture: &Texture, whole_periods: bool) -> Result<(Texture, Periods)> {
    check_source("source", texture)?;
    let pixels = texture.size().0 * texture.size().1;
    crate::budget::admit(&super::remix_memory(super::Remix::Tile, pixels, pixels))?;
    let periods = if whole_periods {
        structural_periods(texture)?
    } else {
        Periods {
            x_px: None,
            y_px: None,
        }
    };
    let (w, h) = texture.size();
    let whole = |side: usize, period: Option<f64>| match period {
        Some(p) => ((side as f64 / p).floor() * p).round() as usize,
        None => side,
    };
    let size = (whole(w, periods.x_px), whole(h, periods.y_px));
    let mut planes = Planes::of(texture).centred_crop(size);
    for channel in &mut planes.channels {
        *channel = periodic_component(channel, size);
    }
    let mm = |p: Option<f64>| p.map(|p| p * texture.pixel_size_mm());
    let provenance = provenance(
        "remix tile",
        &[texture],
        json!({
            "whole_periods": whole_periods,
            "period_x_mm": mm(periods.x_px),
            "period_y_mm": mm(periods.y_px),
            "width_px": size.0,
            "height_px": size.1,
        }),
    );
    Ok((planes.into_texture(Edges::Periodic, provenance)?, periods))
}
