//! Make / Ninja depfiles: `TARGET: DEP DEP...`, one rule, with the paths escaped the
//! way GCC writes them and Ninja's and Make's parsers read them (a space as `\ `, `#`
//! as `\#`, `$` as `$$`, backslashes before a space or `#` doubled).
//!
//! The target of a bake is its record, `OUTPUT/.iblbake-set.json`: it is rewritten by
//! every bake and its mtime refreshed by an up-to-date skip, so Make and Ninja see the
//! output newer than the probe after either.

use crate::io::output_set::RECORD;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// The primary output of a bake into `output`: the set's record.
#[must_use]
pub fn target(output: &Path) -> PathBuf {
    output.join(RECORD)
}

/// `path` escaped for a depfile.
#[must_use]
pub fn escape(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    let chars: Vec<char> = path.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        match c {
            ' ' | '#' => {
                // Backslashes right before an escaped character are doubled, or the
                // reader takes the last of them as the escape.
                let run = chars[..i].iter().rev().take_while(|&&b| b == '\\').count();
                out.extend(std::iter::repeat_n('\\', run));
                out.push('\\');
                out.push(c);
            }
            '$' => out.push_str("$$"),
            c => out.push(c),
        }
    }
    out
}

/// The depfile text: `target: deps...` on one line (continued with `\` per dep).
#[must_use]
pub fn render(target: &Path, deps: &[&Path]) -> String {
    let mut s = format!("{}:", escape(&target.to_string_lossy()));
    for d in deps {
        s.push_str(" \\\n  ");
        s.push_str(&escape(&d.to_string_lossy()));
    }
    s.push('\n');
    s
}

/// Writes the depfile `path` naming `deps` against `target`, atomically.
///
/// # Errors
/// [`Error::Io`] naming the depfile.
pub fn write(path: &Path, target: &Path, deps: &[&Path]) -> Result<()> {
    crate::io::atomic::write_atomic(path, render(target, deps).as_bytes())
}

/// Fails unless a depfile can be written at `path` beside the output folder `output`:
/// its folder exists and it is not inside the output folder (which each bake replaces
/// whole, and where a foreign file would stop the next bake).
///
/// # Errors
/// [`Error::InvalidInput`] naming the depfile.
pub fn check(path: &Path, output: &Path) -> Result<()> {
    let bad = |reason: String| Error::InvalidInput {
        path: path.to_path_buf(),
        reason,
    };
    if path.file_name().is_none() {
        return Err(bad("names no file".into()));
    }
    if super::normalize(path).starts_with(super::normalize(output)) {
        return Err(bad(format!(
            "the depfile must lie outside the output folder {} (each bake replaces that folder whole)",
            output.display()
        )));
    }
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => {
            Err(bad(format!("folder {} does not exist", dir.display())))
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_like_gcc() {
        assert_eq!(escape("a b#c$d"), "a\\ b\\#c$$d");
        assert_eq!(escape("x\\ y"), "x\\\\\\ y");
        assert_eq!(escape("plain/path.exr"), "plain/path.exr");
        assert_eq!(
            render(Path::new("o/.iblbake-set.json"), &[Path::new("p q.exr")]),
            "o/.iblbake-set.json: \\\n  p\\ q.exr\n"
        );
    }
}
