//! Property tests: no input makes the robot, slice or CSV parsers panic; valid inputs round-trip.

use drmap::model::planar::Robot;
use drmap::slice::Slice;
use proptest::prelude::*;

fn joints() -> Vec<String> {
    ["q1", "q2", "q3", "q4"].map(String::from).into()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn robot_toml_never_panics(text in "\\PC{0,200}") {
        let _ = Robot::from_toml(&text, "fuzz.toml");
    }

    #[test]
    fn robot_toml_with_plausible_keys_never_panics(
        fields in proptest::collection::vec(
            (prop::sample::select(vec!["length", "mass", "com", "inertia", "friction", "colour"]),
             prop_oneof![Just("-1".to_string()), Just("nan".to_string()), Just("inf".to_string()),
                         Just("\"x\"".to_string()), (0.0f64..2.0).prop_map(|x| x.to_string())]),
            0..6),
        links in 0usize..10,
    ) {
        let link: String = fields.iter().map(|(k, v)| format!("{k} = {v}\n")).collect();
        let text = format!("[[link]]\n{link}").repeat(links);
        match Robot::from_toml(&text, "fuzz.toml") {
            Ok(robot) => {
                prop_assert!((2..=8).contains(&robot.n()));
                prop_assert_eq!(Robot::from_toml(&robot.to_toml(), "again").unwrap(), robot);
            }
            Err(e) => prop_assert!(e.to_string().starts_with("fuzz.toml: ")),
        }
    }

    #[test]
    fn slice_expressions_never_panic(axis in "\\PC{0,30}", set in "[-+*/() q0-9.e]{0,30}") {
        let _ = Slice::parse(4, &[axis], &[]);
        let _ = Slice::parse(4, &["q2=0:10:3".into()], &[format!("q1={set}")]);
    }

    #[test]
    fn linear_expressions_evaluate_like_arithmetic(a in -5i32..5, b in 1i32..5, c in -90i32..90) {
        let expr = format!("q1=({a})*q2/{b} + ({c}) - q4");
        let s = Slice::parse(4, &["q2=0:10:3".into(), "q4=-5:5:2".into()], &[expr]).unwrap();
        let q1 = s.config(3)[0].to_degrees(); // q2 = 5, q4 = 5
        let want = a as f64 * 5.0 / b as f64 + c as f64 - 5.0;
        prop_assert!((q1 - want).abs() < 1e-9, "{} {}", q1, want);
    }

    #[test]
    fn csv_never_panics(text in "\\PC{0,200}") {
        let _ = drmap::export::csv::parse_configs(&text, "fuzz.csv", &joints());
        let _ = drmap::export::csv::parse_records(&text);
    }

    #[test]
    fn csv_of_numbers_parses(rows in proptest::collection::vec(proptest::collection::vec(-360.0f64..360.0, 4), 1..20)) {
        let mut text = "q1,q2,q3,q4\n".to_string();
        for r in &rows {
            text += &r.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(",");
            text += "\n";
        }
        prop_assert!(drmap::export::csv::parse_configs(&text, "ok.csv", &joints()).is_ok());
    }
}
