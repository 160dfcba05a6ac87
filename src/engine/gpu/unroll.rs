//! Loop unrolling of the shaders' text: every `for (var i = A; i < B; i++) { … }` whose start is
//! a `u32` literal and whose bound is one, or a module-scope `const NAME: u32 = …u;` of the same
//! text, becomes B − A blocks `{ const i = Ku; … }`, innermost loops included. Every array index
//! that runs over such a loop is then a constant expression before any driver sees the shader.
//!
//! Why here and not in the driver: a driver unrolls a loop only while its body is small, and a
//! loop it keeps rolled indexes its arrays by a register. A SIMD driver (lavapipe) keeps such an
//! array in memory and reads and writes it lane by lane, which made the spatial shader's shared
//! stages (Cholesky, Gram–Schmidt, the null space) run at a fraction of the CPU twin's speed. A
//! loop of another form (the spatial shader's link loop, `jj + 1u < N`; loops bounded by an
//! `override`) is left as it is, its body unrolled within. Written here rather than taken from a
//! crate: naga has no unrolling pass, and the rule is this small on text whose loops all have
//! the one form.

use std::collections::HashMap;

/// `source` with its constant-bound loops unrolled (see the module's documentation). Comments
/// are kept outside unrolled loops and dropped inside them.
pub fn unroll(source: &str) -> String {
    let constants = module_constants(source);
    let mut out = String::with_capacity(source.len() * 4);
    expand(source, &constants, &mut out);
    out
}

/// Module-scope `const NAME: u32 = VALUEu;` lines, by name.
fn module_constants(source: &str) -> HashMap<&str, u32> {
    source
        .lines()
        .filter_map(|line| {
            let rest = line.strip_prefix("const ")?;
            let (name, rest) = rest.split_once(": u32 = ")?;
            let value = rest.strip_suffix(';')?;
            Some((name, literal(value)?))
        })
        .collect()
}

/// The value of a `u32` literal such as `12u`.
fn literal(text: &str) -> Option<u32> {
    text.trim().strip_suffix('u')?.parse().ok()
}

/// A loop that unrolls: its counter's name, its range and its body (between the braces).
struct Loop<'a> {
    name: &'a str,
    range: std::ops::Range<u32>,
    body: &'a str,
    /// Bytes of the text the loop takes, from `for` to its closing brace.
    len: usize,
}

/// Appends `text` to `out` with every loop that unrolls unrolled.
fn expand(text: &str, constants: &HashMap<&str, u32>, out: &mut String) {
    let mut rest = text;
    while let Some(at) = next_for(rest) {
        out.push_str(&rest[..at]);
        let tail = &rest[at..];
        match parse_loop(tail, constants) {
            Some(lp) => {
                let mut body = String::new();
                expand(lp.body, constants, &mut body);
                let body = strip_comments(&body);
                for k in lp.range {
                    out.push_str(&format!("{{ const {} = {k}u;{body}}}", lp.name));
                }
                rest = &tail[lp.len..];
            }
            None => {
                // Not of the form: keep `for` and go on inside.
                out.push_str("for");
                rest = &tail[3..];
            }
        }
    }
    out.push_str(rest);
}

/// Where the next `for` keyword of code (not of a comment) starts.
fn next_for(text: &str) -> Option<usize> {
    let bytes = text.as_bytes();
    let mut i = 0;
    while i + 3 <= bytes.len() {
        if bytes[i..].starts_with(b"//") {
            i += text[i..].find('\n').unwrap_or(text.len() - i);
            continue;
        }
        let word_start = i == 0 || !is_ident(bytes[i - 1]);
        let word_end = bytes.get(i + 3).is_none_or(|b| !is_ident(*b));
        if word_start && word_end && bytes[i..].starts_with(b"for") {
            return Some(i);
        }
        i += 1;
    }
    None
}

fn is_ident(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

/// `for (var NAME = START; NAME < BOUND; NAME++) { BODY }` at the start of `text`, if its start
/// and bound are known.
fn parse_loop<'a>(text: &'a str, constants: &HashMap<&str, u32>) -> Option<Loop<'a>> {
    let open = text.find('(')?;
    let close = open + text[open..].find(')')?;
    let header = text[open + 1..close].trim();
    let mut parts = header.split(';').map(str::trim);
    let init = parts.next()?.strip_prefix("var ")?;
    let (name, start) = init.split_once('=')?;
    let name = name.trim();
    let start = literal(start)?;
    let (counter, bound) = parts.next()?.split_once('<')?;
    if counter.trim() != name || bound.starts_with('=') {
        return None;
    }
    let bound = bound.trim();
    let bound = literal(bound).or_else(|| constants.get(bound).copied())?;
    if parts.next()? != format!("{name}++") || parts.next().is_some() {
        return None;
    }
    let brace = close + 1 + text[close + 1..].find('{')?;
    if !text[close + 1..brace].trim().is_empty() {
        return None;
    }
    let end = brace + matching_brace(&text[brace..])?;
    Some(Loop {
        name,
        range: start..bound.max(start),
        body: &text[brace + 1..end],
        len: end + 1,
    })
}

/// The offset of the brace that closes the one `text` starts with, comments skipped.
fn matching_brace(text: &str) -> Option<usize> {
    let mut depth = 0usize;
    let mut chars = text.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        match c {
            '/' if chars.peek().is_some_and(|(_, n)| *n == '/') => {
                for (_, n) in chars.by_ref() {
                    if n == '\n' {
                        break;
                    }
                }
            }
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return Some(i);
                }
            }
            _ => {}
        }
    }
    None
}

/// `text` without its `//` comments (an unrolled body is repeated; its comments need not be).
fn strip_comments(text: &str) -> String {
    text.lines()
        .map(|line| line.find("//").map_or(line, |at| &line[..at]))
        .collect::<Vec<_>>()
        .join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn validate(source: &str) -> naga::Module {
        let module = naga::front::wgsl::parse_str(source)
            .unwrap_or_else(|e| panic!("{}\n{source}", e.emit_to_string(source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::all(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{e:?}\n{source}"));
        module
    }

    #[test]
    fn constant_loops_become_blocks_and_others_stay() {
        let source = "const N: u32 = 3u;
override M: u32;
fn f(x: array<f32, N>) -> f32 {
    var s = 0.0;
    // a comment with for (var i = 0u; i < N; i++) { in it
    for (var i = 0u; i < N; i++) {
        for (var j = 1u; j < 3u; j++) {
            if j < i { s = s + x[i] * x[j]; } // inner comment
        }
    }
    for (var k = 0u; k + 1u < N; k++) { s = s + x[k]; }
    for (var k = 0u; k < M; k++) { s = s + 1.0; }
    for (var k = 0u; k <= N; k++) { s = s + 1.0; }
    return s;
}";
        let out = unroll(source);
        validate(&out);
        // 3 outer blocks, each with 2 inner ones
        assert_eq!(out.matches("const i = ").count(), 3);
        assert_eq!(out.matches("const j = ").count(), 6);
        assert!(out.contains("{ const i = 2u;") && out.contains("{ const j = 1u;"));
        assert!(!out.contains("const j = 0u") && !out.contains("inner comment"));
        // the comment outside a loop stays, and the loops of other forms stay rolled
        assert!(out.contains("// a comment with for (var i = 0u; i < N; i++) { in it"));
        assert!(out.contains("for (var k = 0u; k + 1u < N; k++)"));
        assert!(out.contains("for (var k = 0u; k < M; k++)"));
        assert!(out.contains("for (var k = 0u; k <= N; k++)"));
        assert_eq!(out.matches("for (").count(), 4);
    }

    #[test]
    fn both_shaders_unroll_to_valid_modules_without_their_constant_loops() {
        let planar = (
            super::super::pipeline::PLANAR,
            crate::model::planar::MAX_LINKS,
        );
        let chain = (super::super::pipeline::CHAIN, crate::model::MAX_JOINTS);
        for (text, most) in [planar, chain] {
            for n in [3, 7, most] {
                for precision in [crate::engine::Precision::F32, crate::engine::Precision::F64] {
                    let source = text.source(precision, n);
                    validate(&source);
                    // every loop left has a bound the text does not fix
                    for line in source
                        .lines()
                        .filter(|l| l.trim_start().starts_with("for ("))
                    {
                        assert!(
                            ["jj + 1u < N", "< AXES", "< PAIRS"]
                                .iter()
                                .any(|b| line.contains(b)),
                            "{}: {line}",
                            text.label
                        );
                    }
                }
            }
        }
    }
}
