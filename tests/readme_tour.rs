//! The README's "A tour of the commands" runs as written: every `drmap …` command of its code
//! block (`\` continuations joined, comments dropped) goes through the real binary, from the
//! repository's root so that `examples/…` resolve, and must succeed. What the test changes,
//! and why:
//!
//! - every `--out` path is moved into a temporary folder (nothing is written into the
//!   repository);
//! - the 4096 × 4096 map's axes are shrunk to 64 steps (`:4096` → `:64`): the command as
//!   written writes 3 × 64 MiB of NPY, which tells nothing more about the command and costs
//!   seconds of disk on a shared machine;
//! - a `--shard K/N` map is run for every K of N (each into its own `parts/K`), so that the
//!   `drmap merge … parts/*` after it finds the N parts it says must be there; `parts/*` is
//!   expanded in the temporary folder, as the shell would;
//! - `drmap bench` (seconds to minutes: 256² … 8192² on every backend) and `drmap paper` (the
//!   README's first command; tests/paper.rs runs it) are too slow for this test: they are only
//!   parsed, by checking that their `--help` names every flag the README gives them;
//! - `drmap check --backend gpu` needs a GPU adapter (lavapipe in CI): without one it prints
//!   `SKIP` and passes, unless `DRMAP_REQUIRE_GPU=1`.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).unwrap()
}

/// The lines of the first ```sh block after `heading`, continuations joined, comments dropped.
fn block_commands(text: &str, heading: &str) -> Vec<String> {
    let start = text
        .find(heading)
        .unwrap_or_else(|| panic!("README.md has no {heading:?}"));
    let mut lines = text[start..]
        .lines()
        .skip_while(|l| !l.starts_with("```sh"));
    lines.next().expect("a ```sh block");
    let mut out = Vec::new();
    let mut current = String::new();
    for line in lines.take_while(|l| !l.starts_with("```")) {
        let line = strip_comment(line);
        match line.trim_end().strip_suffix('\\') {
            Some(head) => {
                current.push_str(head);
                current.push(' ');
            }
            None => {
                current.push_str(&line);
                if !current.trim().is_empty() {
                    out.push(current.trim().to_string());
                }
                current.clear();
            }
        }
    }
    assert!(
        current.trim().is_empty(),
        "a continuation runs off the block"
    );
    out
}

/// The line without its shell comment (a `#` at the start of a word, outside quotes).
fn strip_comment(line: &str) -> String {
    let (mut quote, mut prev_space) = (None, true);
    for (i, c) in line.char_indices() {
        match (quote, c) {
            (None, '\'' | '"') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '#') if prev_space => return line[..i].to_string(),
            _ => {}
        }
        prev_space = c.is_whitespace();
    }
    line.to_string()
}

/// Words as the shell splits them (quotes removed; no variables or escapes in the tour).
fn words(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut word: Option<String> = None;
    let mut quote = None;
    for c in line.chars() {
        match (quote, c) {
            (None, '\'' | '"') => {
                quote = Some(c);
                word.get_or_insert_with(String::new);
            }
            (Some(q), c) if c == q => quote = None,
            (None, c) if c.is_whitespace() => out.extend(word.take()),
            (_, c) => word.get_or_insert_with(String::new).push(c),
        }
    }
    assert!(quote.is_none(), "unbalanced quote in {line:?}");
    out.extend(word);
    out
}

/// What one run of a command wrote: its `--out` path (in the temporary folder), if any.
struct Rewritten {
    args: Vec<String>,
    out: Option<PathBuf>,
}

/// The tour's arguments with `--out` moved into `tmp`, the 4096-step axes shrunk and globs
/// expanded there.
fn rewrite(args: &[String], tmp: &Path) -> Rewritten {
    let mut out_path = None;
    let mut rewritten = Vec::new();
    let mut k = 0;
    while k < args.len() {
        let a = &args[k];
        if a == "--out" {
            let p = tmp.join(&args[k + 1]);
            rewritten.extend(["--out".to_string(), p.display().to_string()]);
            out_path = Some(p);
            k += 2;
            continue;
        }
        if let Some(dir) = a.strip_suffix("/*") {
            let mut parts: Vec<PathBuf> = std::fs::read_dir(tmp.join(dir))
                .unwrap_or_else(|e| panic!("{dir}/*: {e}"))
                .map(|e| e.unwrap().path())
                .collect();
            parts.sort();
            rewritten.extend(parts.iter().map(|p| p.display().to_string()));
        } else {
            rewritten.push(a.replace(":4096", ":64"));
        }
        k += 1;
    }
    Rewritten {
        args: rewritten,
        out: out_path,
    }
}

/// Runs `drmap args…` from the repository's root; the command's output.
fn run(args: &[String]) -> std::process::Output {
    Command::cargo_bin("drmap")
        .unwrap()
        .current_dir(root())
        .args(args)
        .output()
        .unwrap()
}

/// Asserts that a command's `--help` names every flag the README gives it.
fn parses(args: &[String]) {
    let help = run(&[args[0].clone(), "--help".into()]);
    assert!(help.status.success(), "drmap {} --help: {help:?}", args[0]);
    let help = String::from_utf8(help.stdout).unwrap();
    for flag in args.iter().filter(|a| a.starts_with("--")) {
        let name = flag.split('=').next().unwrap();
        assert!(
            help.contains(&format!("{name} ")) || help.contains(&format!("{name}\n")),
            "drmap {} --help has no {name}",
            args[0]
        );
    }
}

fn gpu_required() -> bool {
    std::env::var("DRMAP_REQUIRE_GPU").as_deref() == Ok("1")
}

/// Runs one tour command (already split into words, `drmap` dropped) and checks what it wrote.
fn run_tour_command(args: &[String], tmp: &Path) -> bool {
    let line = args.join(" ");
    let r = rewrite(args, tmp);
    let output = run(&r.args);
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        if args.iter().any(|a| a == "gpu") && stderr.contains("--backend gpu") && !gpu_required() {
            eprintln!("SKIP: drmap {line}: no GPU adapter: {stderr}");
            return false;
        }
        panic!("drmap {line} failed:\n{stderr}");
    }
    match &r.out {
        Some(p) if args[0] == "map" || args[0] == "merge" => {
            assert!(
                p.join("map.json").is_file(),
                "drmap {line}: no map.json in {p:?}"
            );
            if args.iter().any(|a| a == "--png") {
                assert!(p.join("drmm_2.png").is_file(), "drmap {line}: no picture");
            }
        }
        Some(p) => {
            let text = std::fs::read_to_string(p).unwrap();
            assert!(text.lines().count() >= 2, "drmap {line}: {p:?} has no rows");
        }
        None if args[0] == "eval" => {
            let text = String::from_utf8(output.stdout).unwrap();
            assert!(text.lines().count() >= 2, "drmap {line}: no rows on stdout");
        }
        None => {}
    }
    true
}

#[test]
fn the_readme_tour_runs_as_written() {
    let commands = block_commands(&readme(), "## A tour of the commands");
    assert!(commands.len() >= 12, "{commands:#?}");
    let tmp = tempfile::tempdir().unwrap();
    let (mut ran, mut parsed) = (0, 0);
    for line in &commands {
        let w = words(line);
        assert_eq!(w[0], "drmap", "the tour runs drmap: {line}");
        let args = &w[1..];
        if ["bench", "paper"].contains(&args[0].as_str()) {
            parses(args);
            parsed += 1;
            continue;
        }
        if let Some(k) = args.iter().position(|a| a == "--shard") {
            let (_, count) = args[k + 1].split_once('/').expect("--shard K/N");
            let count: usize = count.parse().unwrap();
            let out = args
                .iter()
                .position(|a| a == "--out")
                .expect("a shard's --out")
                + 1;
            let dir = Path::new(&args[out]).parent().unwrap().to_path_buf();
            for part in 1..=count {
                let mut a = args.to_vec();
                a[k + 1] = format!("{part}/{count}");
                a[out] = dir.join(part.to_string()).display().to_string();
                ran += usize::from(run_tour_command(&a, tmp.path()));
            }
            continue;
        }
        ran += usize::from(run_tour_command(args, tmp.path()));
    }
    assert_eq!(parsed, 1, "bench is in the tour");
    assert!(ran >= 18, "{ran} commands ran");
    // the merged map is the map one run writes (merge checks the parts; here, its size)
    let whole = drmap::export::map::MapMeta::load(&tmp.path().join("out/whole")).unwrap();
    assert_eq!(whole.shape, [179, 179]);
}

#[test]
fn every_example_file_is_used_by_the_tour() {
    let tour = block_commands(&readme(), "## A tour of the commands").join("\n");
    let mut files = 0;
    for e in std::fs::read_dir(root().join("examples")).unwrap() {
        let name = format!("examples/{}", e.unwrap().file_name().to_string_lossy());
        assert!(
            tour.contains(&name),
            "{name} is not named by the README's tour"
        );
        files += 1;
    }
    assert!(files >= 5);
}

#[test]
fn the_paper_command_parses() {
    // the README's first command, `cargo run --release -- paper`, is drmap paper
    let two = block_commands(&readme(), "## Two commands");
    assert!(
        two.iter()
            .any(|l| l.starts_with("cargo run --release -- paper")),
        "{two:?}"
    );
    parses(&["paper".to_string(), "--out".to_string()]);
}

#[test]
fn the_parser_joins_continuations_and_drops_comments() {
    let text = "## T\n\n```sh\n# a comment\ndrmap a --x 'q1=-q2/2' \\\n   --y 1   # trailing\n\ndrmap b\n```\n";
    let c = block_commands(text, "## T");
    assert_eq!(c, ["drmap a --x 'q1=-q2/2'     --y 1", "drmap b"]);
    assert_eq!(words(&c[0]), ["drmap", "a", "--x", "q1=-q2/2", "--y", "1"]);
    assert_eq!(strip_comment("a '#not' b#c # d"), "a '#not' b#c ");
}
