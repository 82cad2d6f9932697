//! The repository stands alone: no source, doc or manifest points at a file outside
//! it (the original design brief, the engineers' notes) or at a tracker issue by
//! number. What it relies on is in docs/design.md and docs/models.md instead.

use std::path::{Path, PathBuf};

/// What must not appear. Spelled in pieces so this file does not match itself.
fn forbidden() -> Vec<String> {
    vec![
        ["..", "/shared"].concat(),
        ["DESIGN", ".md"].concat(),
        ["seed", "-errata"].concat(),
        ["notes", "/"].concat(),
        ["notes", " §"].concat(),
    ]
}

/// `issue ` followed by a digit (a tracker number).
fn cites_an_issue(line: &str) -> bool {
    let pat = ["iss", "ue "].concat();
    line.match_indices(&pat).any(|(i, _)| {
        line[i + pat.len()..]
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit())
    })
}

/// Every `.rs`, `.md`, `.toml`, `.py` and `.sh` file under `dir`, skipping build output,
/// git and installed environments.
fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    for e in rd.flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if p.is_dir() {
            if !["target", ".git", ".venv", "node_modules"].contains(&name.as_str()) {
                files(&p, out);
            }
        } else if [".rs", ".md", ".toml", ".py", ".sh"]
            .iter()
            .any(|x| name.ends_with(x))
        {
            out.push(p);
        }
    }
}

/// `file:line: text` of every offending line under `root`.
fn offending_lines(root: &Path) -> Vec<String> {
    let pats = forbidden();
    let mut all = Vec::new();
    files(root, &mut all);
    all.sort();
    let mut bad = Vec::new();
    for f in all {
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        for (i, line) in text.lines().enumerate() {
            if pats.iter().any(|p| line.contains(p.as_str())) || cites_an_issue(line) {
                let rel = f.strip_prefix(root).unwrap_or(&f);
                bad.push(format!("{}:{}: {}", rel.display(), i + 1, line.trim()));
            }
        }
    }
    bad
}

#[test]
fn nothing_cites_a_file_outside_the_repository_or_an_issue_number() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let bad = offending_lines(root);
    assert!(
        bad.is_empty(),
        "point these at docs/design.md or docs/models.md instead:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_check_finds_what_it_looks_for() {
    let dir = std::env::temp_dir().join(format!("hilo-standalone-{}", std::process::id()));
    let nested = dir.join("docs");
    std::fs::create_dir_all(&nested).unwrap();
    std::fs::create_dir_all(dir.join("target")).unwrap();
    let cite = ["see ", "DESIGN", ".md §4"].concat();
    std::fs::write(nested.join("a.md"), format!("fine\n{cite}\n")).unwrap();
    std::fs::write(dir.join("b.rs"), ["// as in iss", "ue 8\n"].concat()).unwrap();
    std::fs::write(dir.join("c.txt"), &cite).unwrap();
    // Build output is not the repository's text.
    std::fs::write(dir.join("target").join("d.md"), &cite).unwrap();
    let bad = offending_lines(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(bad.len(), 2, "{bad:?}");
    assert!(bad[0].starts_with("b.rs:1:"), "{bad:?}");
    assert!(bad[1].starts_with("docs/a.md:2:"), "{bad:?}");
}
