//! `iblbake bench` (feature `bench`): time against error. `sweep` holds the knobs'
//! sweep, the brute-force reference on a texel grid and the Pareto front; `cases` the
//! probes and sizes; `run` the timed whole bakes; `report` raw.csv, summary.md and
//! `plot` the plot; `formats` the size axis (bytes per cube format x zstd, `--formats`);
//! `charlie` the sheen cube's time and error per mip (`--charlie`).

pub mod cases;
pub mod charlie;
pub mod checker;
pub mod family;
pub mod family_run;
pub mod formats;
pub mod plot;
pub mod provenance;
pub mod report;
pub mod run;
pub mod sweep;

pub use cases::BenchConfig;
pub use report::write_report;
pub use run::{run, BenchReport};
