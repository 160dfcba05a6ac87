//! The CSV files of the command line: reading the configurations of `drmap eval` (SPEC §7),
//! the column layout of its output, comma-separated number lists, and opening output files.
//!
//! The reader is a small RFC 4180 parser (no dependency): fields separated by commas, optionally
//! in double quotes with `""` for a quote inside, lines ended by `\n` or `\r\n`, a UTF-8 byte-order
//! mark ignored, empty lines skipped. Every field keeps its raw text, so the columns that `eval`
//! does not read are written back exactly as they were.

use crate::error::{Error, Result};
use crate::export::atomic::AtomicFile;
use std::path::Path;

/// One field: its raw text as it stood in the file (quotes included) and its value.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// The text between the separators, unchanged.
    pub raw: String,
    /// The value: unquoted, `""` turned into `"`.
    pub value: String,
}

/// One record (a row of fields) and the line of the file where it starts (1-based).
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Line of the file where the record starts.
    pub line: usize,
    /// Its fields, left to right.
    pub fields: Vec<Field>,
}

/// Splits CSV text into records. Errors name the line (and column) of the fault.
pub fn parse_records(text: &str) -> std::result::Result<Vec<Record>, String> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut records = Vec::new();
    let mut chars = text.char_indices().peekable();
    let mut line = 1;
    while chars.peek().is_some() {
        let start_line = line;
        let mut fields = Vec::new();
        loop {
            // One field.
            let start = chars.peek().map_or(text.len(), |&(i, _)| i);
            let mut value = String::new();
            let mut end = start;
            if let Some(&(_, '"')) = chars.peek() {
                chars.next();
                let mut closed = false;
                while let Some((i, c)) = chars.next() {
                    if c == '"' {
                        if let Some(&(_, '"')) = chars.peek() {
                            chars.next();
                            value.push('"');
                        } else {
                            closed = true;
                            end = i + 1;
                            break;
                        }
                    } else {
                        if c == '\n' {
                            line += 1;
                        }
                        value.push(c);
                    }
                }
                if !closed {
                    return Err(format!(
                        "line {start_line}, column {}: unterminated quoted field",
                        fields.len() + 1
                    ));
                }
                match chars.peek() {
                    None | Some(&(_, ',')) | Some(&(_, '\n')) => {}
                    Some(&(i, '\r')) if text[i + 1..].starts_with('\n') || i + 1 == text.len() => {}
                    Some(_) => {
                        return Err(format!(
                            "line {line}, column {}: text after the closing quote of a quoted field",
                            fields.len() + 1
                        ));
                    }
                }
            } else {
                while let Some(&(i, c)) = chars.peek() {
                    if c == ',' || c == '\n' {
                        break;
                    }
                    chars.next();
                    end = i + c.len_utf8();
                }
                // A `\r` before the line's end belongs to the line ending.
                let raw = &text[start..end];
                let at_line_end = matches!(chars.peek(), None | Some(&(_, '\n')));
                let raw = if at_line_end {
                    raw.strip_suffix('\r').unwrap_or(raw)
                } else {
                    raw
                };
                end = start + raw.len();
                value.push_str(raw);
            }
            fields.push(Field {
                raw: text[start..end].to_string(),
                value,
            });
            // After a quoted field a `\r\n` may follow: skip the `\r`.
            if let Some(&(_, '\r')) = chars.peek() {
                chars.next();
            }
            match chars.next() {
                Some((_, ',')) => continue,
                Some((_, '\n')) => {
                    line += 1;
                    break;
                }
                None => break,
                Some((_, c)) => unreachable!("a field ends at ',' or a line end, not {c:?}"),
            }
        }
        let blank = fields.len() == 1 && fields[0].raw.is_empty();
        if !blank {
            records.push(Record {
                line: start_line,
                fields,
            });
        }
    }
    Ok(records)
}

/// The configurations of an `eval` input: the header and every row with its angles.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigTable {
    /// The header's fields, raw, in file order.
    pub header: Vec<String>,
    /// The rows, in file order.
    pub rows: Vec<ConfigRow>,
}

/// One configuration row.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigRow {
    /// Line of the file.
    pub line: usize,
    /// Every field, raw, in file order (carried through to the output).
    pub raw: Vec<String>,
    /// q₁…qₙ in degrees, as read.
    pub q_deg: Vec<f64>,
}

/// Reads and validates the configurations of `path` for an arm whose joints are `joints`.
pub fn read_configs(path: &Path, joints: &[String]) -> Result<ConfigTable> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_configs(&text, &path.display().to_string(), joints)
}

/// Whether a column name is one that `eval` appends (an index column or `within_limits`).
pub fn is_output_column(name: &str) -> bool {
    if name == "drmsi" || name == "within_limits" {
        return true;
    }
    name.split_once('_').is_some_and(|(kind, link)| {
        ["drmm", "rmm", "manip", "dynmanip", "reach"].contains(&kind)
            && !link.is_empty()
            && link.bytes().all(|b| b.is_ascii_digit())
    })
}

/// Parses and validates configuration CSV text; `source_name` names it in errors.
///
/// The header must name each of `q1`…`qn` exactly once (whitespace around names is ignored);
/// other columns are carried through, except names that the output would repeat (`q5` for a
/// 4-link arm, or an index column such as `drmm_1`), which are refused. Every row must have as many
/// fields as the header and a finite number in each `qK` column. A header with no rows is valid.
pub fn parse_configs(text: &str, source_name: &str, joints: &[String]) -> Result<ConfigTable> {
    let n = joints.len();
    let err = |message: String| Error::Csv {
        path: source_name.to_string(),
        message,
    };
    let records = parse_records(text).map_err(err)?;
    let Some((head, body)) = records.split_first() else {
        return Err(err(format!(
            "empty file (expected a header naming q1…q{n}, in degrees)"
        )));
    };
    let names: Vec<&str> = head.fields.iter().map(|f| f.value.trim()).collect();
    let mut q_col = vec![None; n];
    for (c, name) in names.iter().enumerate() {
        let at = format!("line {}, column {}", head.line, c + 1);
        let by_name = joints.iter().position(|j| j == name).map(|k| k + 1);
        if let Some(k) = by_name.or_else(|| joint_number(name)) {
            if k == 0 || k > n {
                return Err(err(format!(
                    "{at}: column '{name}', but the robot has {n} joints (q1…q{n})"
                )));
            }
            if let Some(first) = q_col[k - 1] {
                return Err(err(format!(
                    "{at}: column '{name}' appears twice (joint {} '{}', also column {})",
                    k,
                    joints[k - 1],
                    first + 1
                )));
            }
            q_col[k - 1] = Some(c);
        } else if is_output_column(name) {
            return Err(err(format!(
                "{at}: column '{name}' is one that eval appends; rename or remove it"
            )));
        }
    }
    let q_col: Vec<usize> = q_col
        .iter()
        .enumerate()
        .map(|(k, c)| {
            c.ok_or_else(|| {
                err(format!(
                    "line {}: no column 'q{}' (the header must name q1…q{n}, in degrees)",
                    head.line,
                    k + 1
                ))
            })
        })
        .collect::<Result<_>>()?;
    let mut rows = Vec::with_capacity(body.len());
    for record in body {
        if record.fields.len() != names.len() {
            return Err(err(format!(
                "line {}: {} fields, but the header has {}",
                record.line,
                record.fields.len(),
                names.len()
            )));
        }
        let mut q_deg = Vec::with_capacity(n);
        for (k, &c) in q_col.iter().enumerate() {
            let at = format!("line {}, column {} (q{})", record.line, c + 1, k + 1);
            let text = record.fields[c].value.trim();
            let x: f64 = text.parse().map_err(|_| {
                if text.is_empty() {
                    err(format!("{at}: empty, expected an angle in degrees"))
                } else {
                    err(format!("{at}: '{text}' is not a number"))
                }
            })?;
            if !x.is_finite() {
                return Err(err(format!("{at}: '{text}' is not a finite number")));
            }
            q_deg.push(x);
        }
        rows.push(ConfigRow {
            line: record.line,
            raw: record.fields.iter().map(|f| f.raw.clone()).collect(),
            q_deg,
        });
    }
    Ok(ConfigTable {
        header: head.fields.iter().map(|f| f.raw.clone()).collect(),
        rows,
    })
}

/// `K` for a column named `qK` (digits only, no sign or leading zero).
fn joint_number(name: &str) -> Option<usize> {
    let digits = name.strip_prefix('q')?;
    let k: usize = digits.parse().ok()?;
    (digits.bytes().all(|b| b.is_ascii_digit()) && k.to_string() == digits).then_some(k)
}

/// Parses a comma-separated list of finite numbers (`"-45, 90,1e-3"`).
pub fn parse_numbers(text: &str) -> std::result::Result<Vec<f64>, String> {
    text.split(',')
        .map(|s| {
            let s = s.trim();
            match s.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                Ok(_) => Err(format!("'{s}' is not a finite number")),
                Err(_) if s.is_empty() => Err(format!("empty entry in '{text}'")),
                Err(_) => Err(format!("'{s}' is not a number")),
            }
        })
        .collect()
}

/// Checks that `path` can name a new output file (its folder exists, it is not a folder itself),
/// before any work is done; the write itself may still fail (permissions, disk full).
pub fn check_output(path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(Error::Argument(format!(
            "{}: is a folder, expected a file name",
            path.display()
        )));
    }
    if path.file_name().is_none() {
        return Err(Error::Argument(format!(
            "{}: not a file name",
            path.display()
        )));
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !folder.is_dir() {
        return Err(Error::Argument(format!(
            "{}: folder '{}' does not exist",
            path.display(),
            folder.display()
        )));
    }
    Ok(())
}

/// [`check_output`], then starts writing `path` atomically (nothing appears until commit).
pub fn create_output(path: &Path) -> Result<AtomicFile> {
    check_output(path)?;
    AtomicFile::create(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn values(r: &Record) -> Vec<&str> {
        r.fields.iter().map(|f| f.value.as_str()).collect()
    }

    #[test]
    fn records_quotes_and_line_endings() {
        let text = "\u{feff}a,\"b,c\",d\r\n\r\n1,\"say \"\"hi\"\"\",\r\n\"two\nlines\",x,y\n";
        let r = parse_records(text).unwrap();
        assert_eq!(r.len(), 3);
        assert_eq!(values(&r[0]), ["a", "b,c", "d"]);
        assert_eq!(r[1].line, 3);
        assert_eq!(values(&r[1]), ["1", "say \"hi\"", ""]);
        assert_eq!(r[1].fields[1].raw, "\"say \"\"hi\"\"\"");
        assert_eq!(r[2].line, 4);
        assert_eq!(values(&r[2]), ["two\nlines", "x", "y"]);
        // no final newline, a lone \r inside a field is kept
        let r = parse_records("a,b\r\n1,2\r3").unwrap();
        assert_eq!(values(&r[1]), ["1", "2\r3"]);
        assert!(
            parse_records("a,\"b\n")
                .unwrap_err()
                .contains("line 1, column 2")
        );
        assert!(
            parse_records("a\n\"b\"c\n")
                .unwrap_err()
                .contains("line 2, column 1")
        );
        assert_eq!(parse_records("").unwrap(), vec![]);
    }

    fn qs(n: usize) -> Vec<String> {
        (1..=n).map(|k| format!("q{k}")).collect()
    }

    #[test]
    fn configs_are_validated_with_line_and_column() {
        let ok = parse_configs("id, q2 ,q1\n7,10,20\n8,-1.5,1e1\n", "in.csv", &qs(2)).unwrap();
        assert_eq!(ok.header, ["id", " q2 ", "q1"]);
        assert_eq!(ok.rows[0].q_deg, [20.0, 10.0]);
        assert_eq!(ok.rows[1].line, 3);
        assert_eq!(ok.rows[1].raw, ["8", "-1.5", "1e1"]);
        let cases = [
            ("", "empty file"),
            ("\n\n", "empty file"),
            ("q1,x\n1,2\n", "line 1: no column 'q2'"),
            ("q1,q2,q1\n", "column 3: column 'q1' appears twice"),
            (
                "q1,q2,q3\n",
                "column 3: column 'q3', but the robot has 2 joints",
            ),
            (
                "q1,q2,drmm_1\n",
                "column 3: column 'drmm_1' is one that eval appends",
            ),
            ("q1,q2\n1,2\n3\n", "line 3: 1 fields, but the header has 2"),
            (
                "q1,q2\n1,abc\n",
                "line 2, column 2 (q2): 'abc' is not a number",
            ),
            ("q1,q2\n1,\n", "line 2, column 2 (q2): empty"),
            (
                "q1,q2\nNaN,1\n",
                "line 2, column 1 (q1): 'NaN' is not a finite number",
            ),
            ("q1,q2\n1,-inf\n", "'-inf' is not a finite number"),
        ];
        for (text, expected) in cases {
            let e = parse_configs(text, "in.csv", &qs(2))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("in.csv: "), "{e}");
            assert!(e.contains(expected), "{text:?}: {e}");
        }
        // joints by name, and a joint named twice by both names
        let names = ["shoulder".to_string(), "elbow".to_string()];
        let ok = parse_configs("elbow,shoulder\n1,2\n", "in.csv", &names).unwrap();
        assert_eq!(ok.rows[0].q_deg, [2.0, 1.0]);
        let e = parse_configs("q1,shoulder,elbow\n", "in.csv", &names).unwrap_err();
        assert!(
            e.to_string()
                .contains("'shoulder' appears twice (joint 1 'shoulder', also column 1)"),
            "{e}"
        );
        // q01 and qx are ordinary columns
        assert!(parse_configs("q1,q2,q01,qx\n", "in.csv", &qs(2)).is_ok());
    }

    #[test]
    fn header_and_numbers() {
        assert!(is_output_column("drmm_12") && is_output_column("within_limits"));
        assert!(
            !is_output_column("drmm_") && !is_output_column("drmm_x") && !is_output_column("q1")
        );
        assert_eq!(parse_numbers("-45, 90,1e-1").unwrap(), [-45.0, 90.0, 0.1]);
        assert!(parse_numbers("1,,2").unwrap_err().contains("empty"));
        assert!(parse_numbers("1,nan").unwrap_err().contains("finite"));
        assert!(
            parse_numbers("x")
                .unwrap_err()
                .contains("'x' is not a number")
        );
    }

    #[test]
    fn output_paths_are_checked_first() {
        let dir = tempfile::tempdir().unwrap();
        assert!(check_output(&dir.path().join("a.csv")).is_ok());
        assert!(check_output(dir.path()).is_err());
        assert!(check_output(&dir.path().join("no/a.csv")).is_err());
        assert!(check_output(Path::new("a.csv")).is_ok());
    }
}
