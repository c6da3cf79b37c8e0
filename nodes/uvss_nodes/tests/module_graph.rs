//! The modules of this crate import one another in one direction (docs/design.md, "Source
//! layout"): ros <- node <- bag <- components <- host <- launch. A module that names one to its
//! right makes an import circle; this test names the file and the line.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use std::path::Path;

const ORDER: [&str; 6] = ["ros", "node", "bag", "components", "host", "launch"];

/// The module group a source file belongs to: its folder under `src/`, or its file stem.
fn group_of(relative: &Path) -> Option<usize> {
    let first = relative.components().next()?.as_os_str().to_str()?;
    let name = first.strip_suffix(".rs").unwrap_or(first);
    ORDER.iter().position(|g| *g == name)
}

fn sources(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_module_names_one_that_depends_on_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut upward = Vec::new();
    for file in &files {
        let relative = file.strip_prefix(&src).unwrap();
        let Some(own) = group_of(relative) else {
            continue;
        };
        let text = std::fs::read_to_string(file).unwrap();
        for (n, line) in text.lines().enumerate() {
            for (i, target) in line.match_indices("crate::") {
                let rest = &line[i + target.len()..];
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if let Some(other) = ORDER.iter().position(|g| *g == name) {
                    if other > own {
                        upward.push(format!("{}:{}: {}", relative.display(), n + 1, line.trim()));
                    }
                }
            }
        }
    }
    assert!(files.len() > 30, "the sources were found: {}", files.len());
    assert!(
        upward.is_empty(),
        "imports against the order {ORDER:?}:\n{}",
        upward.join("\n")
    );
}
