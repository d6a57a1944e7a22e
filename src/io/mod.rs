//! The only module that touches files and formats.
