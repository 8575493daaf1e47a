//! The repository's own cross-references: every `docs/model.md §n` (or `§n.m`) the code and tests cite
//! names a section of docs/model.md that exists (`## n.` heading; `m`, item m of its numbered list),
//! and the book's "Repository structure" (docs/architecture.md) names the folders and crates there are, and only those.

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
            let number: String = text[at + "docs/model.md §".len()..].chars().take_while(|c| c.is_ascii_digit() || *c == '.').collect();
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

/// The paths the book's architecture chapter's tree names: the first column of each line of its
/// first `text` block; a path indented by two is inside the last unindented one, deeper indents
/// carry a description on, and "a/, b/" names two.
fn structure_paths(chapter: &str) -> Vec<String> {
    let section = chapter.split("# Repository structure\n").nth(1).expect("docs/architecture.md has a 'Repository structure' heading");
    let block = section.split("```text\n").nth(1).and_then(|b| b.split("```").next()).expect("the section has a text block");
    let mut paths = Vec::new();
    let mut parent = String::new();
    for line in block.lines() {
        let indent = line.len() - line.trim_start().len();
        if indent > 2 {
            continue; // a description carried over to the next line
        }
        let indented = indent == 2;
        let column = line.trim_start().split("  ").next().unwrap_or("").trim();
        for name in column.split(", ") {
            let name = name.trim_end_matches(',');
            if indented {
                paths.push(format!("{parent}{name}"));
            } else {
                parent = name.to_string();
                paths.push(name.to_string());
            }
        }
    }
    paths
}

#[test]
fn the_documented_structure_matches_the_tree() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let chapter = fs::read_to_string(root.join("docs/architecture.md")).unwrap();
    let named = structure_paths(&chapter);
    assert!(named.len() >= 15, "the tree names too little: {named:?}");
    for path in &named {
        assert!(root.join(path).exists(), "docs/architecture.md names {path}, which does not exist");
    }
    // Every crate, and every folder of the crates' and the command's sources, has its line.
    let folders_of = |dir: &str| -> Vec<String> {
        let mut found: Vec<String> = fs::read_dir(root.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.is_dir())
            .map(|p| format!("{dir}/{}/", p.file_name().unwrap().to_string_lossy()))
            .collect();
        found.sort();
        found
    };
    let mut expected = folders_of("crates");
    expected.extend(folders_of("src"));
    expected.extend(folders_of("crates/shutter-model/src"));
    for folder in expected {
        assert!(named.contains(&folder), "{folder} has no line in docs/architecture.md: {named:?}");
    }
}

/// The FMU binary's dependencies are the model, the adapters, the FMI layer and their numeric crates:
/// none of the command's (argument parsing, pictures, progress bars, the thread pool, zip). An FMU
/// that carried them would build slower and ship code no importer runs.
#[test]
fn the_fmu_binary_depends_on_nothing_of_the_command() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tree = std::process::Command::new(env!("CARGO"))
        .args(["tree", "--locked", "--offline", "-p", "fmu-binary", "-e", "normal", "--prefix", "none"])
        .current_dir(root)
        .output()
        .expect("cargo runs");
    assert!(tree.status.success(), "cargo tree failed: {}", String::from_utf8_lossy(&tree.stderr));
    let crates: Vec<String> =
        String::from_utf8_lossy(&tree.stdout).lines().filter_map(|l| l.split_whitespace().next()).map(str::to_string).collect();
    assert!(crates.iter().any(|c| c == "shutter-model") && crates.iter().any(|c| c == "fmi-slave"), "{crates:?}");
    for banned in ["shutter-fmu", "clap", "plotters", "indicatif", "image", "rayon", "zip", "csv", "tempfile"] {
        assert!(!crates.iter().any(|c| c == banned), "the FMU binary depends on {banned}: {crates:?}");
    }
}

/// Every crate the Windows and the aarch64 Linux builds of the FMU library alone use
/// (`scripts/cross.sh PLATFORM build -p fmu-binary`, the user's build) has the features it has when
/// the test programs are built beside it (scripts/test.sh, tests/win64.rs, tests/aarch64_linux.rs):
/// else cargo compiles the shared crates twice.
#[test]
fn the_cross_built_libraries_resolve_alike_alone_and_beside_the_test_programs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for target in ["x86_64-pc-windows-gnu", "aarch64-unknown-linux-gnu"] {
        let resolved = |packages: &[&str]| -> std::collections::BTreeSet<String> {
            let mut command = std::process::Command::new(env!("CARGO"));
            command.current_dir(root).args(["tree", "--locked", "--offline", "--target", target, "-e", "normal,build"]);
            for p in packages {
                command.args(["-p", p]);
            }
            let out = command.args(["-f", "{p}|{f}", "--prefix", "none"]).output().expect("cargo tree runs");
            assert!(out.status.success(), "cargo tree: {}", String::from_utf8_lossy(&out.stderr));
            String::from_utf8_lossy(&out.stdout).lines().map(|l| l.trim_end_matches(" (*)").to_string()).collect()
        };
        let alone = resolved(&["fmu-binary"]);
        let beside = resolved(&["fmu-binary", "fmi2-host", "fmu-faults"]);
        let differing: Vec<&String> = alone.difference(&beside).collect();
        assert!(differing.is_empty(), "{target}: resolved otherwise beside the test programs: {differing:?}");
    }
}
