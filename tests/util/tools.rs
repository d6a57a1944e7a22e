//! Outside tools the tests cross-check against: the official KTX validator and
//! OpenImageIO. A missing tool is a loud SKIPPED, and a failure when `CI` or
//! `IBLBAKE_REQUIRE_TOOLS` is set, so CI cannot pass by skipping.

use std::path::{Path, PathBuf};
use std::process::Command;

/// True where a missing tool must fail the test instead of skipping it.
pub fn tools_required() -> bool {
    std::env::var_os("IBLBAKE_REQUIRE_TOOLS").is_some()
        || std::env::var("CI").is_ok_and(|v| v == "true" || v == "1")
}

pub fn skip(what: &str, how: &str) -> Option<PathBuf> {
    if tools_required() {
        panic!("{what} is required here (CI / IBLBAKE_REQUIRE_TOOLS) but missing: {how}");
    }
    eprintln!(
        "SKIPPED: {what} not found ({how}); set IBLBAKE_REQUIRE_TOOLS=1 to make this a failure"
    );
    None
}

/// The official validator `ktx2check` (built by scripts/build-ktx2check.sh).
pub fn ktx2check() -> Option<PathBuf> {
    let p = std::env::var_os("IBLBAKE_KTX2CHECK")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("target/ktx-tools/bin/ktx2check")
        });
    if p.is_file() {
        Some(p)
    } else {
        skip("ktx2check", "run scripts/build-ktx2check.sh")
    }
}

/// Runs the validator on `file`; Err with its report if the file is invalid.
pub fn validate_ktx2(tool: &Path, file: &Path) -> Result<(), String> {
    let out = Command::new(tool)
        .arg(file)
        .output()
        .expect("ktx2check runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // Custom (non-KTX-prefixed) metadata is a warning by design: the contract requires it.
    if out.status.success() {
        Ok(())
    } else {
        Err(text)
    }
}

/// A Python interpreter with OpenImageIO importable.
pub fn oiio_python() -> Option<PathBuf> {
    let py = std::env::var_os("IBLBAKE_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("python3"));
    let ok = Command::new(&py)
        .args(["-c", "import OpenImageIO, numpy"])
        .status()
        .is_ok_and(|s| s.success());
    if ok {
        Some(py)
    } else {
        skip(
            "OpenImageIO (python3 -c 'import OpenImageIO')",
            "pip install openimageio",
        )
    }
}

/// Ninja (Debian `ninja-build`, installed by scripts/test.sh).
pub fn ninja() -> Option<PathBuf> {
    let ok = Command::new("ninja")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        Some(PathBuf::from("ninja"))
    } else {
        skip(
            "ninja",
            "apt-get install ninja-build, or run scripts/test.sh",
        )
    }
}
