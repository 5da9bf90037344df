//! The per-pixel models of the solvers, by the code `solver_model.png` stores for each pixel
//! ([`super::Solution::model`]). The codes are a file format: a model keeps its code for good,
//! and a new model takes the next free one.

/// The model that solved a pixel, as stored per pixel in [`super::Solution::model`] (the code is the
/// value of `solver_model.png`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum PixelModel {
    /// Lambertian least squares over every observation.
    LeastSquares = 0,
    /// Lambertian least squares after rejecting shadows and highlights ([`super::robust`]).
    Robust = 1,
    /// Lambertian on the diffuse magnitude of SUV colour space ([`super::dichromatic`]).
    Dichromatic = 2,
    /// Lambertian + Blinn–Phong lobe, shadows rejected ([`super::specular`]).
    SpecularLobe = 3,
    /// Lambertian on the diffuse magnitude of SUV colour space and Lambertian + Blinn–Phong lobe
    /// on its illuminant axis, jointly ([`super::specular`]).
    DichromaticLobe = 4,
    /// Lambertian least squares on the observations the fit predicts lit and not in cast
    /// shadow (the `shared-lobe` solver where the capture's lobe does not fit better).
    Unshadowed = 5,
}

impl PixelModel {
    /// Every model, by code.
    pub const ALL: [PixelModel; 6] = [
        PixelModel::LeastSquares,
        PixelModel::Robust,
        PixelModel::Dichromatic,
        PixelModel::SpecularLobe,
        PixelModel::DichromaticLobe,
        PixelModel::Unshadowed,
    ];

    /// The name in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            PixelModel::LeastSquares => "least-squares",
            PixelModel::Robust => "robust",
            PixelModel::Dichromatic => "dichromatic",
            PixelModel::SpecularLobe => "specular-lobe",
            PixelModel::DichromaticLobe => "dichromatic-lobe",
            PixelModel::Unshadowed => "unshadowed",
        }
    }

    /// The model of a stored code, if it is one.
    pub fn from_code(code: u8) -> Option<PixelModel> {
        PixelModel::ALL.into_iter().find(|m| *m as u8 == code)
    }
}
