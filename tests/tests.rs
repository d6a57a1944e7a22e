//! The one integration test binary (like ripgrep's `tests/tests.rs`).

mod util;

mod formats;
mod lut;
