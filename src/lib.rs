//! iblbake: bakes image-based-lighting assets from equirect HDR light probes.
//!
//! Pipeline (see `docs/architecture.md`): `io` decodes a probe into a
//! [`texture::Equirect`]; `bake` plans every decision that is not per-texel (roughness
//! per mip, sample sets); a backend (`backend::cpu`) runs the kernels; `io` writes the
//! containers (KTX2, PNG, EXR) atomically. The numeric contract of every output is
//! `docs/conventions.md`; `math` holds its formulas as pure functions.

#![warn(missing_docs)]

pub mod backend;
pub mod bake;
pub mod bench;
pub mod compare;
pub mod error;
pub mod io;
pub mod math;
pub mod texture;

pub use error::{Error, Result};

/// The producer string written into every output (`KTXwriter` and manifests).
pub const PRODUCER: &str = concat!("iblbake ", env!("CARGO_PKG_VERSION"));
