//! CPU-side data types shared by every stage and backend. No I/O here.

pub mod equirect;
pub mod lut;

pub use equirect::{Equirect, ProbeStats};
pub use lut::BrdfLut;
