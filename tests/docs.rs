//! The repository cites its own reference: every section of a Markdown file (the file, `#`, the
//! heading's anchor, as in docs/indices.md#rank-rule) that a source file, a test, the shader, a
//! script, the README, the docs or a command's `--help` cites is a heading of that file, and
//! nothing cites a document a clone does not hold (the old specification, the
//! project's shared folder, the seed folder).

use assert_cmd::Command;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// GitHub's anchor of a heading: lowercase, every character that is not a letter, a digit, a
/// space, `-` or `_` removed, spaces turned into `-`.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a Markdown file's headings (outside fenced code), with GitHub's `-1`, `-2`, …
/// for repeated ones.
fn anchors(markdown: &str) -> Vec<String> {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut out = Vec::new();
    let mut fenced = false;
    for line in markdown.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if fenced || hashes == 0 || hashes > 6 || !line[hashes..].starts_with(' ') {
            continue;
        }
        let base = slug(&line[hashes..]);
        let k = seen.entry(base.clone()).or_insert(0);
        out.push(if *k == 0 {
            base.clone()
        } else {
            format!("{base}-{k}")
        });
        *k += 1;
    }
    out
}

/// Every citation of a Markdown section in `text`: (the file's path as written, the anchor).
fn citations(text: &str) -> Vec<(String, String)> {
    let path_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '/');
    let anchor_char = |c: char| c.is_alphanumeric() || matches!(c, '_' | '-');
    let mut out = Vec::new();
    for (at, _) in text.match_indices(".md#") {
        let before = &text[..at];
        let start = before
            .char_indices()
            .rev()
            .find(|&(_, c)| !path_char(c))
            .map_or(0, |(i, c)| i + c.len_utf8());
        let after = &text[at + 4..];
        let end = after.find(|c: char| !anchor_char(c)).unwrap_or(after.len());
        if start == at {
            continue; // no file name before it (this file's own search pattern)
        }
        let path = format!("{}.md", &before[start..]);
        // a trailing '-' or '.' of the sentence is not part of the anchor
        let anchor = after[..end].trim_end_matches(['-', '.']).to_string();
        out.push((path, anchor));
    }
    out
}

/// The files whose text users or readers of the code see.
fn cited_from() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| {
                ["rs", "md", "wgsl", "sh", "toml", "csv", "urdf"].contains(&x.to_str().unwrap())
            }) {
                out.push(p);
            }
        }
    }
    let mut files = Vec::new();
    for dir in [
        "src", "tests", "benches", "shaders", "scripts", "docs", "examples",
    ] {
        walk(&root().join(dir), &mut files);
    }
    for f in ["README.md", "CHANGELOG.md", "Cargo.toml"] {
        files.push(root().join(f));
    }
    files.sort();
    files
}

/// Checks every citation in `text` (found in `source`, whose relative links start in `dir`);
/// returns the broken ones.
fn broken(text: &str, source: &str, dir: &Path) -> Vec<String> {
    let mut bad = Vec::new();
    for (path, anchor) in citations(text) {
        // `docs/x.md` from anywhere is the repository's; a bare `x.md` inside docs/ is docs/x.md
        let file = [dir.join(&path), root().join(&path)]
            .into_iter()
            .find(|p| p.is_file());
        match file {
            None => bad.push(format!("{source}: {path}#{anchor}: no such file")),
            Some(file) => {
                let text = std::fs::read_to_string(&file).unwrap();
                if !anchors(&text).contains(&anchor) {
                    bad.push(format!(
                        "{source}: {path}#{anchor}: no such heading (has {:?})",
                        anchors(&text)
                    ));
                }
            }
        }
    }
    bad
}

#[test]
fn anchors_are_githubs() {
    assert_eq!(slug("Planar TOML format"), "planar-toml-format");
    assert_eq!(slug("map.json"), "mapjson");
    assert_eq!(slug("drmap check"), "drmap-check");
    assert_eq!(slug("A tour of the commands"), "a-tour-of-the-commands");
    assert_eq!(
        anchors("# A\n```sh\n# not a heading\n```\n## B b\n## B b\n#no\n"),
        ["a", "b-b", "b-b-1"]
    );
    assert_eq!(
        citations("see docs/indices.md#rank-rule; and (docs/outputs.md#mapjson)."),
        [
            ("docs/indices.md".to_string(), "rank-rule".to_string()),
            ("docs/outputs.md".to_string(), "mapjson".to_string())
        ]
    );
}

#[test]
fn every_cited_section_exists() {
    let mut bad = Vec::new();
    let mut count = 0;
    for file in cited_from() {
        let text = std::fs::read_to_string(&file).unwrap();
        count += citations(&text).len();
        let source = file.strip_prefix(root()).unwrap().display().to_string();
        bad.extend(broken(&text, &source, file.parent().unwrap()));
    }
    assert!(bad.is_empty(), "broken citations:\n{}", bad.join("\n"));
    // the sources do cite the docs (so that this test tests something)
    assert!(count >= 40, "only {count} citations found");
}

#[test]
fn help_cites_sections_that_exist() {
    let mut cited = 0;
    for command in [
        "", "eval", "simulate", "map", "check", "merge", "bench", "paper",
    ] {
        let mut cmd = Command::cargo_bin("drmap").unwrap();
        if !command.is_empty() {
            cmd.arg(command);
        }
        let out = cmd.arg("--help").output().unwrap();
        assert!(out.status.success(), "drmap {command} --help: {out:?}");
        let text = String::from_utf8(out.stdout).unwrap();
        cited += citations(&text).len();
        let bad = broken(&text, &format!("drmap {command} --help"), root());
        assert!(bad.is_empty(), "{}", bad.join("\n"));
        assert!(
            !text.contains(concat!("SP", "EC")),
            "drmap {command} --help cites the old specification"
        );
    }
    assert!(cited >= 2, "the help cites the docs {cited} times");
}

#[test]
fn nothing_cites_a_document_the_repository_does_not_hold() {
    // (spelt in pieces, so that this file does not find itself)
    let forbidden = [
        concat!("SP", "EC"),
        concat!("shared", "/"),
        concat!("seed", "/"),
    ];
    let mut bad = Vec::new();
    for file in cited_from() {
        let text = std::fs::read_to_string(&file).unwrap();
        for (n, line) in text.lines().enumerate() {
            for word in forbidden {
                if line.contains(word) {
                    bad.push(format!(
                        "{}:{}: {}",
                        file.strip_prefix(root()).unwrap().display(),
                        n + 1,
                        line.trim()
                    ));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn the_docs_index_links_every_page_and_the_paper_is_cited_by_title() {
    let index = std::fs::read_to_string(root().join("docs/README.md")).unwrap();
    let mut pages = 0;
    for e in std::fs::read_dir(root().join("docs")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".md") && name != "README.md" {
            pages += 1;
            assert!(
                index.contains(&format!("({name})")),
                "docs/README.md does not link {name}"
            );
        }
    }
    assert!(pages >= 5, "{pages} pages");
    // (whitespace and Markdown quote marks flattened, since the title wraps)
    let flat = |text: &str| {
        text.replace("\n> ", " ")
            .split_whitespace()
            .collect::<Vec<_>>()
            .join(" ")
    };
    let title = "Dynamic Reconfiguration Manipulability Analysis of Redundant Robot";
    assert!(
        flat(&index).contains(title),
        "docs/README.md lacks the paper's title"
    );
    for author in ["Feng", "Kobayashi", "Minami", "Yanou"] {
        assert!(index.contains(author), "docs/README.md lacks {author}");
    }
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    assert!(
        flat(&readme).contains(&format!("\"{title}\"")),
        "README.md does not cite the paper by its title"
    );
}
