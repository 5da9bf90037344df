//! The solvers a user can name, in the order they are listed (the baseline first), and the
//! default. Registering a solver is one entry here; its file holds the rest.

use super::engine::Entry;
use super::solvers::robust::Robust;
use super::solvers::shared_lobe::SharedLobeFit;
use super::solvers::{auto::Auto, dichromatic::Dichromatic, least_squares::LeastSquares};

/// A solver as options, reports and the C ABI name it.
pub(super) struct Registration {
    /// The name in options and reports.
    pub(super) name: &'static str,
    /// One line for help texts.
    pub(super) summary: &'static str,
    /// Its implementation.
    pub(super) method: &'static dyn Entry,
}

/// Every solver, the baseline first.
pub(super) static SOLVERS: &[Registration] = &[
    Registration {
        name: "least-squares",
        summary: "least squares over every observation (Woodham 1980); the baseline",
        method: &LeastSquares,
    },
    Registration {
        name: "robust",
        summary: "shadows and highlights rejected per pixel, then least squares on the rest",
        method: &Robust,
    },
    Registration {
        name: "dichromatic",
        summary: "coloured pixels solved on the specular-free part of their colour, near-grey ones robustly",
        method: &Dichromatic,
    },
    Registration {
        name: "auto",
        summary: "per pixel what the data supports: colour, a Blinn–Phong lobe of its own or the capture's",
        method: &Auto,
    },
    Registration {
        name: "shared-lobe",
        summary: "Lambertian plus one highlight lobe shared by the capture, shadows left out",
        method: &SharedLobeFit,
    },
];

/// The solver a reconstruction uses unless told otherwise.
pub(super) const DEFAULT: &str = "least-squares";
