//! The backend-independent plan: every decision that is not per texel (the settings and
//! their validation, sizes, roughness per mip, sample sets, the sparse set and the
//! source pyramid) is made here once, and every backend runs it.

pub mod bound;
pub mod certify;
pub mod charlie;
pub mod fast;
pub mod lut;
pub mod memory;
pub mod moments;
pub mod scene;
pub mod settings;
pub mod source;
pub mod source_cube;
pub mod sparse;
pub mod specular;
pub mod target;
pub mod tiles;
