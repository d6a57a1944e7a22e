//! Backends run the plan's kernels. The CPU backend (rayon) is the reference; the GPU
//! backend (wgpu compute) runs the same plan and is tested for agreement with it.

pub mod cpu;
pub mod gpu;

/// Which backend a bake asks for (`--backend`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    /// A GPU adapter when one opens, else the CPU (with one info line saying why).
    Auto,
    /// The CPU.
    Cpu,
    /// A GPU adapter, or an error.
    Gpu,
}

impl std::str::FromStr for BackendChoice {
    type Err = crate::Error;
    fn from_str(s: &str) -> crate::Result<Self> {
        match s {
            "auto" => Ok(BackendChoice::Auto),
            "cpu" => Ok(BackendChoice::Cpu),
            "gpu" => Ok(BackendChoice::Gpu),
            _ => Err(crate::Error::invalid(
                "--backend",
                s,
                "expected auto, cpu or gpu",
            )),
        }
    }
}
