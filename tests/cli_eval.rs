//! `drmap eval` driven through the real binary: the output layout, the values against
//! `drmap::indices::reference`, and every class of bad input.

use assert_cmd::Command;
use drmap::indices::{self, IndexOptions, RankRule};
use drmap::model::planar::Robot;
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use std::path::Path;

fn drmap() -> Command {
    Command::cargo_bin("drmap").unwrap()
}

/// The index columns for a 4-link arm, in the order docs/outputs.md#eval-csv gives.
fn index_names(n: usize) -> Vec<String> {
    let links = |p: &str, last: usize| (1..=last).map(|j| format!("{p}_{j}")).collect::<Vec<_>>();
    [
        links("drmm", n - 1),
        links("rmm", n - 1),
        vec!["drmsi".to_string()],
        links("manip", n),
        links("dynmanip", n),
        links("reach", n - 1),
        links("drmm_minsv", n - 1),
        links("drmm_invcond", n - 1),
        links("rmm_minsv", n - 1),
        links("rmm_invcond", n - 1),
        links("manip_minsv", n),
        links("manip_invcond", n),
        links("dynmanip_minsv", n),
        links("dynmanip_invcond", n),
    ]
    .concat()
}

/// The expected index values, from the library's reference, in the output's column order.
fn expected(robot: &Robot, q_deg: &[f64], opts: &IndexOptions, u: Vector2<f64>) -> Vec<f64> {
    let q: Vec<f64> = q_deg.iter().map(|d| d.to_radians()).collect();
    let model = robot.model().unwrap();
    let i = indices::reference(&model, &q, opts).unwrap();
    let u = nalgebra::Vector3::new(0.0, u.x, u.y);
    let reach = (1..robot.n()).map(|j| indices::reach(&model, &q, j, u).unwrap());
    let (low, ratio) = (&i.minsv, &i.invcond);
    [
        i.drmm.clone(),
        i.rmm.clone(),
        vec![i.drmsi],
        i.manip.clone(),
        i.dynmanip.clone(),
        reach.collect(),
        low.drmm.clone(),
        ratio.drmm.clone(),
        low.rmm.clone(),
        ratio.rmm.clone(),
        low.manip.clone(),
        ratio.manip.clone(),
        low.dynmanip.clone(),
        ratio.dynmanip.clone(),
    ]
    .concat()
}

/// Bitwise equality, NaN equal to NaN.
fn same(a: f64, b: f64) -> bool {
    a == b || (a.is_nan() && b.is_nan())
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap();
}

/// Random configurations of the paper arm, in degrees, with a stretched (singular) one.
fn configs(count: usize) -> Vec<[f64; 4]> {
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let mut qs: Vec<[f64; 4]> = (0..count)
        .map(|_| std::array::from_fn(|_| rng.random_range(-180.0..180.0)))
        .collect();
    qs.push([30.0, 0.0, 0.0, 0.0]);
    qs
}

#[test]
fn output_is_the_input_then_every_index_equal_to_the_reference() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    let out = dir.path().join("out.csv");
    let qs = configs(40);
    // q columns out of order, a column before and a quoted one with a comma after
    let mut text = String::from("id, q2,q1,q3,q4,note\n");
    for (k, q) in qs.iter().enumerate() {
        text += &format!("{k},{},{},{},{},\"r{k}, ok\"\n", q[1], q[0], q[2], q[3]);
    }
    write(&input, &text);
    let output = drmap()
        .args(["eval", "--preset", "paper", "--configs"])
        .arg(&input)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let robot = Robot::preset("paper").unwrap();
    let opts = IndexOptions::default();
    let z = Vector2::new(0.0, 1.0);
    let result = std::fs::read_to_string(&out).unwrap();
    let mut lines = result.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let mut wanted = vec!["id", " q2", "q1", "q3", "q4", "note"];
    let names = index_names(4);
    wanted.extend(names.iter().map(String::as_str));
    assert_eq!(header, wanted);
    // the six carried columns, drmm, rmm, drmsi, manip, dynmanip, reach, then minsv and invcond
    // of drmm, rmm (three links each), manip and dynmanip (four)
    assert_eq!(header.len(), 6 + 3 + 3 + 1 + 4 + 4 + 3 + 4 * 3 + 4 * 4);
    let mut rows = 0;
    for (k, (line, q)) in lines.zip(&qs).enumerate() {
        let prefix = format!("{k},{},{},{},{},\"r{k}, ok\",", q[1], q[0], q[2], q[3]);
        assert!(line.starts_with(&prefix), "{line}");
        let values: Vec<f64> = line[prefix.len()..]
            .split(',')
            .map(|s| s.parse().unwrap())
            .collect();
        let want = expected(&robot, q, &opts, z);
        assert_eq!(values.len(), want.len());
        for (c, (a, b)) in values.iter().zip(&want).enumerate() {
            assert!(same(*a, *b), "row {k} column {}: {a} vs {b}", names[c]);
        }
        rows += 1;
    }
    assert_eq!(rows, qs.len());
    // the stretched arm is undefined, written as NaN
    assert!(result.lines().last().unwrap().contains("NaN"));
    // nothing but the input and the output in the folder
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn options_reach_the_indices_and_stdout_is_the_default() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    let qs = configs(5);
    let mut text = String::from("q1,q2,q3,q4\n");
    for q in &qs {
        text += &format!("{},{},{},{}\n", q[0], q[1], q[2], q[3]);
    }
    write(&input, &text);
    let output = drmap()
        .args(["eval", "--preset", "paper-rod", "--configs"])
        .arg(&input)
        .args([
            "--scale",
            "100",
            "--weights",
            "1,0.5,2",
            "--rank",
            "numerical",
        ])
        .args([
            "--rank-tol",
            "1e-9",
            "--reach-dir",
            "3,-4",
            "--backend",
            "reference",
        ])
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let robot = Robot::preset("paper-rod").unwrap();
    let opts = IndexOptions {
        rank: RankRule::Numerical { tol: 1e-9 },
        scale: 100.0,
        weights: Some(vec![1.0, 0.5, 2.0]),
        ..IndexOptions::default()
    };
    let u = Vector2::new(0.6, -0.8);
    let stdout = String::from_utf8(output.stdout).unwrap();
    let mut lines = stdout.lines();
    assert!(lines.next().unwrap().starts_with("q1,q2,q3,q4,drmm_1,"));
    let mut rows = 0;
    for (line, q) in lines.zip(&qs) {
        let values: Vec<f64> = line
            .split(',')
            .skip(4)
            .map(|s| s.parse().unwrap())
            .collect();
        let want = expected(&robot, q, &opts, u);
        assert!(
            values.iter().zip(&want).all(|(a, b)| same(*a, *b)),
            "{line}"
        );
        rows += 1;
    }
    assert_eq!(rows, qs.len());
    // the defaults give a different DRMSI: the options were not ignored
    let default = expected(&robot, &qs[0], &IndexOptions::default(), u);
    let with = expected(&robot, &qs[0], &opts, u);
    assert!((default[6] - with[6]).abs() > 1.0);
}

#[test]
fn bom_crlf_and_quoted_fields_are_carried_through_as_they_stood() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    // a byte-order mark, CRLF line ends, an empty line, quoted fields with commas, doubled
    // quotes and a line break, a quoted angle, spaces around an unquoted field
    let text = "\u{feff}\"label, long\",q1,q2,q3,q4\r\n\
                \"a \"\"b\"\", c\",10,20,30,40\r\n\
                \r\n\
                \"two\r\nlines\", 11 ,\"21\",31,41\r\n";
    write(&input, text);
    let output = drmap()
        .args(["eval", "--preset", "paper", "--configs"])
        .arg(&input)
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let stdout = String::from_utf8(output.stdout).unwrap();
    assert!(
        stdout.starts_with("\"label, long\",q1,q2,q3,q4,drmm_1,"),
        "{stdout}"
    );
    let robot = Robot::preset("paper").unwrap();
    let z = Vector2::new(0.0, 1.0);
    for (prefix, q) in [
        ("\"a \"\"b\"\", c\",10,20,30,40,", [10.0, 20.0, 30.0, 40.0]),
        (
            "\"two\r\nlines\", 11 ,\"21\",31,41,",
            [11.0, 21.0, 31.0, 41.0],
        ),
    ] {
        let at = stdout
            .find(prefix)
            .unwrap_or_else(|| panic!("{prefix:?} in {stdout}"));
        let line = stdout[at + prefix.len()..].lines().next().unwrap();
        let values: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        let want = expected(&robot, &q, &IndexOptions::default(), z);
        assert_eq!(values.len(), want.len());
        assert!(
            values.iter().zip(&want).all(|(a, b)| same(*a, *b)),
            "{line}"
        );
    }
    assert_eq!(stdout.matches("drmm_1").count(), 1);
}

/// Runs eval with `args`, expects exit code 1 and one line of stderr starting with "Error:" that
/// contains every `needle`, no panic, and nothing written into `dir` beyond what was there.
fn assert_refused(dir: &Path, args: &[&str], needles: &[&str]) {
    let before = std::fs::read_dir(dir).unwrap().count();
    let output = drmap().current_dir(dir).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(output.stdout.is_empty(), "{args:?}: wrote to stdout");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    assert!(stderr.starts_with("Error:"), "{args:?}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "{args:?}: {needle:?} not in {stderr}"
        );
    }
    assert_eq!(
        std::fs::read_dir(dir).unwrap().count(),
        before,
        "{args:?}: left a file behind"
    );
    assert!(!dir.join("out.csv").exists());
}

#[test]
fn bad_configs_name_the_file_the_line_and_the_column() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "missing.csv",
            "q1,q2,q4\n1,2,3\n",
            vec!["missing.csv", "line 1", "'q3'"],
        ),
        (
            "word.csv",
            "q1,q2,q3,q4\n1,2,3,4\n1,2,abc,4\n",
            vec!["word.csv", "line 3", "column 3", "'abc'"],
        ),
        (
            "nan.csv",
            "x,q1,q2,q3,q4\na,1,2,3,4\nb,1,NaN,3,4\n",
            vec!["nan.csv", "line 3", "column 3", "NaN"],
        ),
        (
            "inf.csv",
            "q1,q2,q3,q4\n1,2,3,inf\n",
            vec!["inf.csv", "line 2", "column 4", "inf"],
        ),
        ("empty.csv", "", vec!["empty.csv", "empty"]),
        (
            "ragged.csv",
            "q1,q2,q3,q4\n1,2,3,4\n\n1,2,3\n",
            vec!["ragged.csv", "line 4", "3 fields"],
        ),
        (
            "blankq.csv",
            "q1,q2,q3,q4\n1,,3,4\n",
            vec!["blankq.csv", "line 2", "column 2"],
        ),
        (
            "quote.csv",
            "q1,q2,q3,q4\n1,2,3,\"4\n",
            vec!["quote.csv", "line 2", "unterminated"],
        ),
        (
            "afterquote.csv",
            "q1,q2,q3,q4\n1,2,\"3\"x,4\n",
            vec![
                "afterquote.csv",
                "line 2",
                "column 3",
                "after the closing quote",
            ],
        ),
        (
            "reserved.csv",
            "q1,q2,q3,q4,\"rmm_2\"\n1,2,3,4,5\n",
            vec![
                "reserved.csv",
                "line 1",
                "column 5",
                "'rmm_2'",
                "eval appends",
            ],
        ),
        (
            "crlfragged.csv",
            "\u{feff}q1,q2,q3,q4\r\n1,2,3,4\r\n1,2,3,4,5\r\n",
            vec!["crlfragged.csv", "line 3", "5 fields, but the header has 4"],
        ),
    ];
    for (name, text, needles) in &cases {
        write(&dir.path().join(name), text);
        let args = [
            "eval",
            "--preset",
            "paper",
            "--configs",
            name,
            "--out",
            "out.csv",
        ];
        assert_refused(dir.path(), &args, needles);
        // and the same without --out: nothing on stdout
        assert_refused(dir.path(), &args[..5], needles);
    }
    assert_refused(
        dir.path(),
        &["eval", "--preset", "paper", "--configs", "absent.csv"],
        &["absent.csv"],
    );
}

#[test]
fn bad_outputs_and_options_are_refused_before_writing() {
    let dir = tempfile::tempdir().unwrap();
    write(&dir.path().join("in.csv"), "q1,q2,q3,q4\n10,20,30,40\n");
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    let base = ["eval", "--preset", "paper", "--configs", "in.csv"];
    let cases: [(&[&str], &[&str]); 9] = [
        (
            &["--out", "/nonexistent/dir/out.csv"],
            &["/nonexistent/dir/out.csv"],
        ),
        (&["--out", "sub"], &["sub", "folder"]),
        (&["--out", "nosuch/out.csv"], &["nosuch"]),
        (&["--backend", "gpu"], &["--backend", "gpu", "reference"]),
        (&["--weights", "1,2"], &["--weights", "2 values"]),
        (&["--weights", "1,x,2"], &["--weights", "'x'"]),
        (&["--scale", "0"], &["--scale"]),
        (&["--reach-dir", "0,0"], &["--reach-dir"]),
        (
            &["--reach-dir", "1,2,3,4"],
            &["--reach-dir", "two numbers Y,Z or three"],
        ),
    ];
    for (extra, needles) in cases {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        assert_refused(dir.path(), &args, needles);
    }
    assert_refused(
        dir.path(),
        &["eval", "--preset", "nope", "--configs", "in.csv"],
        &["nope", "paper"],
    );
}

#[test]
fn every_invalid_robot_file_is_refused_naming_file_link_and_field() {
    let dir = tempfile::tempdir().unwrap();
    write(&dir.path().join("in.csv"), "q1,q2,q3\n10,20,30\n");
    let link = "[[link]]\nlength = 0.3\nmass = 1.0\ncom = 0.15\ninertia = 0.03\n";
    let good = link.repeat(3);
    let second = |from: &str, to: &str| format!("{link}{}{link}", link.replacen(from, to, 1));
    let cases = [
        (
            second("mass = 1.0\n", ""),
            vec!["link 2", "'mass'", "missing"],
        ),
        (
            second("length = 0.3", "length = -0.3"),
            vec!["link 2", "'length'"],
        ),
        (
            second("inertia = 0.03", "inertia = -1"),
            vec!["link 2", "'inertia'"],
        ),
        (second("com = 0.15", "com = nan"), vec!["link 2", "'com'"]),
        (second("mass = 1.0", "mass = inf"), vec!["link 2", "'mass'"]),
        (
            second("com = 0.15", "com = 0.15\ncolour = 3"),
            vec!["link 2", "'colour'"],
        ),
        (format!("speed = 2\n{good}"), vec!["'speed'"]),
        (link.to_string(), vec!["1 links"]),
        (link.repeat(9), vec!["9 links"]),
        (format!("{link}length = 0.3\n"), vec!["line"]),
    ];
    for (k, (toml, needles)) in cases.iter().enumerate() {
        let name = format!("robot{k}.toml");
        write(&dir.path().join(&name), toml);
        let mut all = vec![name.as_str()];
        all.extend(needles.iter().copied());
        let args = [
            "eval",
            "--robot",
            &name,
            "--configs",
            "in.csv",
            "--out",
            "out.csv",
        ];
        assert_refused(dir.path(), &args, &all);
    }
    // the good file works, and the same CSV then gives an output
    write(&dir.path().join("good.toml"), &good);
    drmap()
        .current_dir(dir.path())
        .args([
            "eval",
            "--robot",
            "good.toml",
            "--configs",
            "in.csv",
            "--out",
            "out.csv",
        ])
        .assert()
        .success();
    assert!(dir.path().join("out.csv").exists());
}

#[test]
fn a_degenerate_robot_is_an_error_not_a_panic() {
    // The last link has all its mass at its joint and no inertia: M would be singular everywhere,
    // so the robot file is refused.
    let dir = tempfile::tempdir().unwrap();
    write(&dir.path().join("in.csv"), "q1,q2,q3\n10,20,30\n");
    let link = "[[link]]\nlength = 0.3\nmass = 1.0\ncom = 0.15\ninertia = 0.03\n";
    let point = "[[link]]\nlength = 0.3\nmass = 1.0\ncom = 0\ninertia = 0\n";
    write(
        &dir.path().join("point.toml"),
        &format!("{link}{link}{point}"),
    );
    let args = [
        "eval",
        "--robot",
        "point.toml",
        "--configs",
        "in.csv",
        "--out",
        "out.csv",
    ];
    assert_refused(dir.path(), &args, &["point.toml", "link 3", "singular"]);
}
