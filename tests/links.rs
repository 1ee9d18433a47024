//! Every link of README.md and docs/*.md resolves: Markdown links `[..](target)` to a
//! file relative to the page, and repository paths in backticks (`docs/method.md`,
//! `examples/scenes/ball_on_flat.toml`, `src/run.rs`) to a file or folder of the
//! checkout. A page that names a file that moved or went fails here.
use std::path::{Path, PathBuf};

const ROOTS: [&str; 9] =
    ["docs/", "examples/", "src/", "cli/", "fmu/", "capi-tests/", "include/", "tests/", ".ci/"];

fn pages(root: &Path) -> Vec<PathBuf> {
    let mut v = vec![root.join("README.md"), root.join("CHANGELOG.md")];
    for e in std::fs::read_dir(root.join("docs")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "md") {
            v.push(p);
        }
    }
    v
}

/// The link targets of `text`: (target, relative to the page rather than the root).
fn targets(text: &str) -> Vec<(String, bool)> {
    let mut out = vec![];
    for part in text.split("](").skip(1) {
        let t = part.split(')').next().unwrap_or("");
        if !t.contains("://") && !t.starts_with('#') && !t.starts_with("mailto:") {
            out.push((t.split('#').next().unwrap().to_string(), true));
        }
    }
    for (k, part) in text.split('`').enumerate() {
        let path_like = part.chars().all(|c| c.is_ascii_alphanumeric() || "/._-".contains(c));
        // A hidden folder below a root (fmu/.venv) is made by a script, not shipped.
        let made = part.split('/').skip(1).any(|c| c.starts_with('.'));
        if k % 2 == 1 && path_like && !made && ROOTS.iter().any(|r| part.starts_with(r)) {
            out.push((part.trim_end_matches('.').to_string(), false));
        }
    }
    out
}

#[test]
fn every_link_of_the_pages_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut broken = vec![];
    for page in pages(root) {
        let text = std::fs::read_to_string(&page).unwrap();
        // CHANGELOG.md is history: it may name files that are gone.
        if page.ends_with("CHANGELOG.md") {
            continue;
        }
        for (t, relative) in targets(&text) {
            let base = if relative { page.parent().unwrap() } else { root };
            if !base.join(&t).exists() {
                broken.push(format!("{}: {t}", page.strip_prefix(root).unwrap().display()));
            }
        }
    }
    assert!(broken.is_empty(), "{} links do not resolve:\n{}", broken.len(), broken.join("\n"));
}
