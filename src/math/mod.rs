//! Pure functions of the contract (`docs/conventions.md`): direction mappings, exact
//! texel solid angles, the microfacet terms, low-discrepancy point sets and the texel
//! coverage of UV triangles.
//!
//! Everything here is f64: these functions define the reference values every backend
//! is measured against. Kernels that need f32 mirror them one to one.

pub mod brdf;
pub mod cell;
pub mod direction;
pub mod footprint;
pub mod polygon;
pub mod quadrature;
pub mod raster;
pub mod sequence;
pub mod sh;
pub mod solid_angle;

pub use glam::DVec3;
