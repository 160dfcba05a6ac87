//! The CSV files of the command line: reading the configurations of `drmap eval` (docs/outputs.md#eval-csv),
//! comma-separated number lists, and opening output files.
//!
//! Records are split by the `csv` crate (RFC 4180: fields separated by commas, optionally in
//! double quotes with `""` for a quote inside, lines ended by `\n`, `\r\n` or `\r`, empty lines
//! skipped); a UTF-8 byte-order mark is ignored. Every field also keeps its raw text, sliced from
//! the file at the byte offsets the reader reports, so the columns that `eval` does not read are
//! written back exactly as they were. A quoted field must be well formed: an unterminated quote or
//! text after a closing quote (which the `csv` crate would accept silently) is an error naming the
//! line and column.

use crate::error::{Error, Result};
use crate::export::atomic::{AtomicFile, Destination, resolve};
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

impl Record {
    /// Where the record has not one field per column of the header, the message that says so.
    pub fn width_error(&self, columns: usize) -> Option<String> {
        (self.fields.len() != columns).then(|| {
            format!(
                "line {}: {} fields, but the header has {}",
                self.line,
                self.fields.len(),
                columns
            )
        })
    }
}

/// Splits CSV text into records. Errors name the line (and column) of the fault.
pub fn parse_records(text: &str) -> std::result::Result<Vec<Record>, String> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut reader = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(text.as_bytes());
    let mut record = ::csv::ByteRecord::new();
    let mut records = Vec::new();
    // Lines are counted from the byte offsets: `line` is the line of byte `counted`.
    let (mut line, mut counted) = (1, 0);
    loop {
        let start = reader.position().byte() as usize;
        match reader.read_byte_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            // Reading from memory, and into bytes: csv has no other error to report here.
            Err(e) => return Err(format!("line {line}: {e}")),
        }
        let end = reader.position().byte() as usize;
        // The span holds the empty lines the reader skipped before the record and its line end.
        let span = &text[start..end];
        let body = span.trim_start_matches(['\r', '\n']);
        let from = start + (span.len() - body.len());
        line += text.as_bytes()[counted..from]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        counted = from;
        let raw = body.trim_end_matches(['\r', '\n']);
        records.push(Record {
            line,
            fields: raw_fields(raw, &record, line)?,
        });
    }
    Ok(records)
}

/// Pairs each field of `record` with its raw text in `raw` (the record's text without its line
/// end). A field is raw text equal to its value, or `"` + value with `"` doubled + `"`: where
/// the text is neither, the quotes were malformed.
fn raw_fields(
    raw: &str,
    record: &::csv::ByteRecord,
    line: usize,
) -> std::result::Result<Vec<Field>, String> {
    let mut fields = Vec::with_capacity(record.len());
    let mut at = 0;
    for (c, value) in record.iter().enumerate() {
        let value = String::from_utf8_lossy(value).into_owned();
        let rest = &raw[at..];
        let text = if rest.starts_with('"') {
            format!("\"{}\"", value.replace('"', "\"\""))
        } else {
            value.clone()
        };
        let ends =
            rest.starts_with(&text) && matches!(rest.as_bytes().get(text.len()), None | Some(b','));
        if !ends {
            let what = if closing_quote(rest).is_some() {
                "text after the closing quote of a quoted field"
            } else {
                "unterminated quoted field"
            };
            return Err(format!("line {line}, column {}: {what}", c + 1));
        }
        at += text.len() + 1;
        fields.push(Field { raw: text, value });
    }
    Ok(fields)
}

/// The byte offset of the quote that closes the quoted field at the start of `text`, if any.
fn closing_quote(text: &str) -> Option<usize> {
    let bytes = text.as_bytes();
    let mut i = 1;
    while i < bytes.len() {
        if bytes[i] == b'"' {
            if bytes.get(i + 1) != Some(&b'"') {
                return Some(i);
            }
            i += 1;
        }
        i += 1;
    }
    None
}

/// The configurations of an `eval` input: the header and every row with its angles.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigTable {
    /// The header's fields, raw, in file order.
    pub header: Vec<String>,
    /// The header's names: its fields unquoted, whitespace around them removed.
    pub names: Vec<String>,
    /// The line of the header (1 unless empty lines come first).
    pub header_line: usize,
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

impl ConfigTable {
    /// Refuses a header that names one of `reserved` (the columns the output appends), naming
    /// the file, line and column.
    pub fn refuse_columns(&self, source_name: &str, reserved: &[String]) -> Result<()> {
        match self
            .names
            .iter()
            .enumerate()
            .find(|(_, name)| reserved.contains(name))
        {
            Some((c, name)) => Err(Error::Csv {
                path: source_name.to_string(),
                message: format!(
                    "line {}, column {}: column '{name}' is one that eval appends; rename or remove it",
                    self.header_line,
                    c + 1
                ),
            }),
            None => Ok(()),
        }
    }
}

/// Reads and validates the configurations of `path` for an arm whose joints are named `joints`.
pub fn read_configs(path: &Path, joints: &[String]) -> Result<ConfigTable> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_configs(&text, &path.display().to_string(), joints)
}

/// Parses and validates configuration CSV text; `source_name` names it in errors.
///
/// Joint k (0-based) is the column named `q{k+1}` or `joints[k]` (whitespace around names is
/// ignored); the header must name each joint exactly once, by either name. Other columns are
/// carried through, except `qK` beyond the last joint, which is refused (the columns that the
/// output appends are checked by the caller, [`ConfigTable::refuse_columns`]). Every row must
/// have as many fields as the header and a finite number in each joint's column. A header with
/// no rows is valid.
pub fn parse_configs(text: &str, source_name: &str, joints: &[String]) -> Result<ConfigTable> {
    let n = joints.len();
    let err = |message: String| Error::Csv {
        path: source_name.to_string(),
        message,
    };
    let q_name = |k: usize| format!("q{}", k + 1);
    let either = |k: usize| {
        if joints[k] == q_name(k) {
            format!("'{}'", q_name(k))
        } else {
            format!("'{}' or '{}'", q_name(k), joints[k])
        }
    };
    let expected = if joints.iter().enumerate().all(|(k, j)| *j == q_name(k)) {
        format!("the header must name q1…q{n}, in degrees")
    } else {
        format!(
            "the header must name each joint as q1…q{n} or {}, in degrees",
            joints.join(", ")
        )
    };
    let records = parse_records(text).map_err(err)?;
    let Some((head, body)) = records.split_first() else {
        return Err(err(format!("empty file ({expected})")));
    };
    let names: Vec<String> = head
        .fields
        .iter()
        .map(|f| f.value.trim().to_string())
        .collect();
    let q_col = joint_columns(&names, head.line, joints, &err)?
        .iter()
        .enumerate()
        .map(|(k, c)| {
            c.ok_or_else(|| {
                err(format!(
                    "line {}: no column {} ({expected})",
                    head.line,
                    either(k)
                ))
            })
        })
        .collect::<Result<Vec<usize>>>()?;
    let rows = body
        .iter()
        .map(|record| config_row(record, &names, &q_col, &err))
        .collect::<Result<Vec<_>>>()?;
    Ok(ConfigTable {
        header: head.fields.iter().map(|f| f.raw.clone()).collect(),
        names,
        header_line: head.line,
        rows,
    })
}

/// The column of each joint (`qK` or its name) in the header `names` on line `line`; a column
/// that names a joint twice or a `qK` past the last joint is refused.
fn joint_columns(
    names: &[String],
    line: usize,
    joints: &[String],
    err: &dyn Fn(String) -> Error,
) -> Result<Vec<Option<usize>>> {
    let n = joints.len();
    let mut q_col: Vec<Option<usize>> = vec![None; n];
    for (c, name) in names.iter().enumerate() {
        let at = format!("line {line}, column {}", c + 1);
        let by_number = joint_number(name)
            .filter(|&k| (1..=n).contains(&k))
            .map(|k| k - 1);
        let by_name = joints.iter().position(|j| j == name);
        let k = match (by_number, by_name) {
            (Some(a), Some(b)) if a != b => {
                return Err(err(format!(
                    "{at}: column '{name}' is ambiguous: joint {} is q{} and joint {} is named '{name}'",
                    a + 1,
                    a + 1,
                    b + 1
                )));
            }
            (Some(k), _) | (None, Some(k)) => k,
            (None, None) => {
                if joint_number(name).is_some() {
                    return Err(err(format!(
                        "{at}: column '{name}', but the robot has {n} joints (q1…q{n})"
                    )));
                }
                continue;
            }
        };
        if let Some(first) = q_col[k] {
            let message = if names[first] == *name {
                format!(
                    "{at}: column '{name}' appears twice (also column {})",
                    first + 1
                )
            } else {
                format!(
                    "{at}: column '{name}' names joint {} again: column {} is '{}'",
                    k + 1,
                    first + 1,
                    names[first]
                )
            };
            return Err(err(message));
        }
        q_col[k] = Some(c);
    }
    Ok(q_col)
}

/// One row of the body: as many fields as the header, a finite number in each joint's column.
fn config_row(
    record: &Record,
    names: &[String],
    q_col: &[usize],
    err: &dyn Fn(String) -> Error,
) -> Result<ConfigRow> {
    if let Some(message) = record.width_error(names.len()) {
        return Err(err(message));
    }
    let mut q_deg = Vec::with_capacity(q_col.len());
    for &c in q_col {
        let at = format!("line {}, column {} ({})", record.line, c + 1, names[c]);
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
    Ok(ConfigRow {
        line: record.line,
        raw: record.fields.iter().map(|f| f.raw.clone()).collect(),
        q_deg,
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

/// Checks that `path` can name an output file before any work is done: `-` (standard output),
/// a FIFO or device, or a file (a link is followed) whose folder exists and that is not a folder
/// itself. The write itself may still fail (permissions, disk full).
pub fn check_output(path: &Path) -> Result<()> {
    let file = match resolve(path)? {
        Destination::Stdout | Destination::Direct(_) => return Ok(()),
        Destination::Replace(file) => file,
    };
    if file.file_name().is_none() {
        return Err(Error::Argument(format!(
            "{}: not a file name",
            path.display()
        )));
    }
    let folder = match file.parent() {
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

/// [`check_output`], then starts writing `path`: atomically for a file (nothing appears until
/// commit), directly for `-`, a FIFO or a device ([`AtomicFile`]).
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

    fn q(n: usize) -> Vec<String> {
        (1..=n).map(|k| format!("q{k}")).collect()
    }

    #[test]
    fn records_quotes_and_line_endings() {
        let text = "\u{feff}a,\"b,c\",d\r\n\r\n1,\"say \"\"hi\"\"\",\r\n\"two\nlines\",x,y\n";
        let r = parse_records(text).unwrap();
        assert_eq!(r.len(), 3);
        assert_eq!(values(&r[0]), ["a", "b,c", "d"]);
        assert_eq!(r[0].fields[1].raw, "\"b,c\"");
        assert_eq!(r[1].line, 3);
        assert_eq!(values(&r[1]), ["1", "say \"hi\"", ""]);
        assert_eq!(r[1].fields[1].raw, "\"say \"\"hi\"\"\"");
        assert_eq!(r[2].line, 4);
        assert_eq!(values(&r[2]), ["two\nlines", "x", "y"]);
        assert_eq!(r[2].fields[0].raw, "\"two\nlines\"");
        // no final newline; a lone \r ends a line (as csv reads it), and is counted as none
        let r = parse_records("a,b\r\n1,2\r3\n\n\n4").unwrap();
        assert_eq!(values(&r[1]), ["1", "2"]);
        assert_eq!(values(&r[2]), ["3"]);
        assert_eq!((r[3].line, values(&r[3])), (5, vec!["4"]));
        // spaces, a quote inside an unquoted field and an empty quoted field are kept raw
        let r = parse_records(" x ,a\"b,\"\"\n").unwrap();
        let raw: Vec<&str> = r[0].fields.iter().map(|f| f.raw.as_str()).collect();
        assert_eq!(raw, [" x ", "a\"b", "\"\""]);
        assert_eq!(values(&r[0]), [" x ", "a\"b", ""]);
        let e = parse_records("a,\"b\n").unwrap_err();
        assert!(e.contains("line 1, column 2: unterminated"), "{e}");
        let e = parse_records("a\n\n\"b\"c\n").unwrap_err();
        assert!(
            e.contains("line 3, column 1: text after the closing quote"),
            "{e}"
        );
        assert_eq!(parse_records("").unwrap(), vec![]);
        assert_eq!(parse_records("\u{feff}").unwrap(), vec![]);
    }

    #[test]
    fn configs_are_validated_with_line_and_column() {
        let ok = parse_configs("id, q2 ,q1\n7,10,20\n8,-1.5,1e1\n", "in.csv", &q(2)).unwrap();
        assert_eq!(ok.header, ["id", " q2 ", "q1"]);
        assert_eq!(ok.names, ["id", "q2", "q1"]);
        assert_eq!(ok.header_line, 1);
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
            ("q1,q2\n1,\"2\n", "line 2, column 2: unterminated"),
        ];
        for (text, expected) in cases {
            let e = parse_configs(text, "in.csv", &q(2))
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("in.csv: "), "{e}");
            assert!(e.contains(expected), "{text:?}: {e}");
        }
        // q01 and qx are ordinary columns
        assert!(parse_configs("q1,q2,q01,qx\n", "in.csv", &q(2)).is_ok());
        // a quoted number is read, its raw text kept
        let t = parse_configs("q1,q2\n\"1.5\",2\n", "in.csv", &q(2)).unwrap();
        assert_eq!(
            (t.rows[0].q_deg[0], t.rows[0].raw[0].as_str()),
            (1.5, "\"1.5\"")
        );
    }

    #[test]
    fn joints_by_name_or_number() {
        let joints: Vec<String> = ["shoulder", "elbow"].map(String::from).into();
        let t = parse_configs("elbow,q1\n10,20\n", "in.csv", &joints).unwrap();
        assert_eq!(t.rows[0].q_deg, [20.0, 10.0]);
        let t = parse_configs("q2,shoulder\n10,20\n", "in.csv", &joints).unwrap();
        assert_eq!(t.rows[0].q_deg, [20.0, 10.0]);
        let e = parse_configs("q1,elbow,shoulder\n", "in.csv", &joints)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("column 3: column 'shoulder' names joint 1 again: column 1 is 'q1'"),
            "{e}"
        );
        let e = parse_configs("q1\n", "in.csv", &joints)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1: no column 'q2' or 'elbow'"), "{e}");
        let e = parse_configs("shoulder,elbow,q3\n1,2,3\n", "in.csv", &joints)
            .unwrap_err()
            .to_string();
        assert!(e.contains("column 'q3', but the robot has 2 joints"), "{e}");
        // a joint named like another joint's number is ambiguous
        let odd: Vec<String> = ["q2", "b"].map(String::from).into();
        let e = parse_configs("q2,b\n", "in.csv", &odd)
            .unwrap_err()
            .to_string();
        assert!(e.contains("column 1: column 'q2' is ambiguous"), "{e}");
    }

    #[test]
    fn reserved_columns_are_refused_with_line_and_column() {
        let t = parse_configs("\nq1,q2,drmm_1\n", "in.csv", &q(2)).unwrap();
        let e = t
            .refuse_columns("in.csv", &["drmm_1".to_string()])
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "in.csv: line 2, column 3: column 'drmm_1' is one that eval appends; rename or remove it"
        );
        assert!(t.refuse_columns("in.csv", &["rmm_1".to_string()]).is_ok());
    }

    #[test]
    fn numbers() {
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
        assert!(check_output(Path::new("-")).is_ok());
        assert!(check_output(Path::new("/dev/null")).is_ok());
        // a link to a missing folder is checked where it points
        std::os::unix::fs::symlink("no/a.csv", dir.path().join("l")).unwrap();
        let e = check_output(&dir.path().join("l")).unwrap_err().to_string();
        assert!(e.contains("folder") && e.contains("does not exist"), "{e}");
    }
}
