//! The CPU backend: one file per stage, with the stems of `shaders/*.wgsl`.

pub mod brdf_lut;
pub mod reference;
pub mod specular;
