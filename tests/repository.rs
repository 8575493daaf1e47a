//! The repository's own cross-references: every `docs/model.md §n` (or `§n.m`) the code and tests cite
//! names a section of docs/model.md that exists (`## n.` heading; `m`, item m of its numbered list).

use std::fs;
use std::path::{Path, PathBuf};

fn sources(dir: &Path, found: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        if path.is_dir() {
            if !path.ends_with("target") {
                sources(&path, found);
            }
        } else if path.extension().is_some_and(|e| e == "rs" || e == "py") {
            found.push(path);
        }
    }
}

/// Section numbers of docs/model.md: "n" for each `## n.` heading, "n.m" for each item `m.` of the
/// numbered list directly under it.
fn sections(model: &str) -> Vec<String> {
    let mut numbers = Vec::new();
    let mut current: Option<String> = None;
    for line in model.lines() {
        if let Some(heading) = line.strip_prefix("## ") {
            current = heading.split_once(". ").map(|(n, _)| n.to_string()).filter(|n| n.chars().all(|c| c.is_ascii_digit()));
            numbers.extend(current.clone());
        } else if let (Some(section), Some((item, _))) = (&current, line.split_once(". ")) {
            if !item.is_empty() && item.chars().all(|c| c.is_ascii_digit()) {
                numbers.push(format!("{section}.{item}"));
            }
        }
    }
    numbers
}

#[test]
fn every_model_section_the_code_cites_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let model = fs::read_to_string(root.join("docs/model.md")).expect("docs/model.md is in the repository");
    let known = sections(&model);
    assert!(known.len() >= 11 + 8, "docs/model.md has sections 1–11 and the eight checks of §11: {known:?}");
    let mut files = Vec::new();
    for dir in ["src", "tests", "crates"] {
        sources(&root.join(dir), &mut files);
    }
    let mut cited = 0;
    for file in files {
        let text = fs::read_to_string(&file).unwrap();
        for (at, _) in text.match_indices("docs/model.md §") {
            let number: String = text[at + "docs/model.md §".len()..]
                .chars()
                .take_while(|c| c.is_ascii_digit() || *c == '.')
                .collect();
            let number = number.trim_end_matches('.');
            if number.is_empty() {
                continue; // this file's own search string
            }
            assert!(known.iter().any(|k| k == number), "{} cites docs/model.md §{number}, which does not exist", file.display());
            cited += 1;
        }
    }
    assert!(cited > 50, "only {cited} citations found: is the search looking in the right place?");
}
