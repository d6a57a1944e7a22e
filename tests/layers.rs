//! The layers of `docs/architecture.md`, enforced: every `crate::` path in `src/` goes
//! to a layer at or below the file's own, and the GPU backend's files never reach into
//! the CPU backend's (shared types live in `plan`, shared math in `math`).

/// Layers, lowest first; a module may import its own layer and those before it.
const LAYERS: [&[&str]; 7] = [
    &["math", "error"],
    &["texture", "compare"],
    &["io"],
    &["plan"],
    &["backend"],
    &["bake"],
    &["bench", "batch", "preview"],
];

fn rank(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// Every `crate::a::b` of the file's code lines (comments skipped), as (a, b).
fn crate_paths(text: &str) -> Vec<(usize, String, String)> {
    let mut v = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or_default();
        let mut rest = code;
        while let Some(k) = rest.find("crate::") {
            let after = &rest[k + "crate::".len()..];
            let ident = |s: &str| -> String {
                s.chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect()
            };
            let first = ident(after);
            let second = after
                .strip_prefix(&first)
                .and_then(|s| s.strip_prefix("::"))
                .map(ident)
                .unwrap_or_default();
            v.push((n + 1, first, second));
            rest = after;
        }
    }
    v
}

#[test]
fn imports_only_go_down_the_layers() {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut wrong = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let top = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy()
            .trim_end_matches(".rs")
            .to_string();
        if top == "lib" {
            continue;
        }
        let own =
            rank(&top).unwrap_or_else(|| panic!("{}: module {top} has no layer", rel.display()));
        let text = std::fs::read_to_string(f).unwrap();
        let in_gpu = rel.starts_with("backend/gpu");
        for (line, first, second) in crate_paths(&text) {
            // Items of the crate root (Error, Result, PRODUCER) are everyone's.
            let Some(r) = rank(&first) else { continue };
            if r > own {
                wrong.push(format!(
                    "{}:{line}: {top} imports crate::{first} (a higher layer)",
                    rel.display()
                ));
            }
            if in_gpu && first == "backend" && second == "cpu" {
                wrong.push(format!(
                    "{}:{line}: the GPU backend imports the CPU backend",
                    rel.display()
                ));
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn the_layer_check_sees_an_upward_import() {
    // The check itself can fail: a planted upward path is found.
    let planted = "use crate::bake::run; // fine comment crate::bench\n";
    let paths = crate_paths(planted);
    assert_eq!(paths, vec![(1, "bake".to_string(), "run".to_string())]);
    assert!(rank("bake").unwrap() > rank("io").unwrap());
}

#[test]
fn no_source_file_is_over_600_lines() {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(f).unwrap().lines().count();
            (n > 600).then(|| format!("{}: {n} lines", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "{}", long.join("\n"));
}
