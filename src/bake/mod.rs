//! The backend-independent plan: every decision that is not per-texel (sizes, sample
//! sets, roughness per mip) is made here once, and every backend runs it.

pub mod fast;
pub mod lut;
pub mod manifest;
pub mod metadata;
pub mod pipeline;
pub mod plan;
pub mod probe;
