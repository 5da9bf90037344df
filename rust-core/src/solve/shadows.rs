//! Which observations a fit may use: those the model predicts lit well outside the attached
//! shadow ([`MIN_SHADING`]) and not in cast shadow ([`CAST_SHADOW_RATIO`]). Shared by the
//! robust, dichromatic and lobe fits.

/// Predicted shading `s·n` below which an observation is taken as (near) the attached shadow.
pub(super) const MIN_SHADING: f32 = 0.2;
/// An observation darker than this fraction of its predicted diffuse value is in cast shadow.
pub(super) const CAST_SHADOW_RATIO: f32 = 0.5;
