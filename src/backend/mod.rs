//! Backends run the plan's kernels. The CPU backend (rayon) is the reference.

pub mod cpu;
