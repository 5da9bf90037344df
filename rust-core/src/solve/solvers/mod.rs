//! The solvers, one file each: a [`super::method::Method`] built from the kernels of
//! [`super`], registered in [`super::registry`].

pub(super) mod auto;
pub(super) mod dichromatic;
pub(super) mod least_squares;
pub(super) mod robust;
pub(super) mod shared_lobe;
