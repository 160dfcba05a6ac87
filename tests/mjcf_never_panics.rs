//! Property test: no MJCF text makes the reader panic, and every refusal names the file.

use drmap::load::ChainOptions;
use drmap::load::mjcf;
use proptest::prelude::*;

/// A small arm whose attributes the test replaces with arbitrary text.
const ARM: &str = r#"<mujoco><compiler angle="{ANGLE}" eulerseq="{SEQ}"/>
<default><joint {JD}/><geom {GD}/></default>
<worldbody><body name="a" {BA}><joint name="j1" {J1}/><geom {G1}/>
<body name="b" {BB}><joint name="j2" {J2}/><inertial {IN}/><site name="s" {SA}/></body></body></worldbody>
<equality>{EQ}</equality></mujoco>"#;

fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        Just(String::new()),
        "[-0-9. e]{0,20}",
        (-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0).prop_map(|(a, b, c)| format!("{a} {b} {c}")),
        Just("0 0 0".to_string()),
        Just("nan 1 2".to_string()),
        Just("1e308 1e308 1e308".to_string()),
    ]
}

fn attr() -> impl Strategy<Value = String> {
    (
        prop::sample::select(vec![
            "pos",
            "quat",
            "euler",
            "axisangle",
            "xyaxes",
            "zaxis",
            "axis",
            "range",
            "type",
            "size",
            "mass",
            "density",
            "fromto",
            "diaginertia",
            "fullinertia",
            "class",
            "ref",
            "limited",
            "damping",
            "armature",
            "childclass",
        ]),
        prop_oneof![
            value(),
            prop::sample::select(vec![
                "hinge", "slide", "ball", "free", "box", "capsule", "mesh", "true", "auto", "main",
            ])
            .prop_map(String::from),
        ],
    )
        .prop_map(|(k, v)| format!("{k}=\"{v}\""))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    #[test]
    fn mjcf_never_panics(
        slots in proptest::collection::vec(proptest::collection::vec(attr(), 0..3), 10),
        angle in prop::sample::select(vec!["degree", "radian", "grad"]),
        seq in "[xyzXYZ]{2,4}",
        eq in prop::sample::select(vec![
            "", r#"<joint joint1="j1"/>"#, r#"<weld body1="b"/>"#, r#"<connect site1="s"/>"#,
        ]),
    ) {
        let mut text = ARM.replace("{ANGLE}", angle).replace("{SEQ}", &seq).replace("{EQ}", eq);
        for (slot, attrs) in ["{JD}", "{GD}", "{BA}", "{J1}", "{G1}", "{BB}", "{J2}", "{IN}", "{SA}"]
            .iter()
            .zip(&slots)
        {
            // a repeated attribute is malformed XML, which is a refusal too
            text = text.replace(slot, &attrs.join(" "));
        }
        for tip in [None, Some("b"), Some("s")] {
            let opts = ChainOptions { tip: tip.map(String::from), ..ChainOptions::default() };
            if let Err(e) = mjcf::parse(&text, "fuzz.xml", None, &opts) {
                prop_assert!(e.to_string().starts_with("fuzz.xml: "), "{}", e);
            }
        }
    }
}
