//! The published package holds what a stranger needs to build and run drmap (sources, shader,
//! font, robot files, the reference in docs/, the tour's files in examples/, licences,
//! changelog) and nothing generated.

use std::process::Command;

#[test]
fn the_package_lists_the_assets_and_nothing_generated() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let output = Command::new(cargo)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["package", "--list", "--allow-dirty", "--offline"])
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let list = String::from_utf8(output.stdout).unwrap();
    let files: Vec<&str> = list.lines().collect();
    for needed in [
        "Cargo.toml",
        "Cargo.lock",
        "README.md",
        "CHANGELOG.md",
        "LICENSE-MIT",
        "LICENSE-APACHE",
        "shaders/planar.wgsl",
        "assets/DejaVuSans.ttf",
        "assets/LICENSE-DejaVu.txt",
        "docs/fig5-drmm.png",
        "docs/atlas-pa10.png",
        "docs/README.md",
        "docs/indices.md",
        "examples/configs.csv",
        "examples/my_arm.urdf",
        "src/lib.rs",
        "src/main.rs",
        "benches/kernels.rs",
    ] {
        assert!(files.contains(&needed), "{needed} missing from {files:?}");
    }
    // every robot file the repository has is packaged
    let robots = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/robots");
    if let Ok(entries) = std::fs::read_dir(&robots) {
        for e in entries {
            let name = format!("assets/robots/{}", e.unwrap().file_name().to_string_lossy());
            if name.ends_with(".urdf") {
                assert!(files.contains(&name.as_str()), "{name} missing");
            }
        }
    }
    // every page of the reference and every file of the README's tour is packaged (the tests
    // read them)
    for dir in ["docs", "examples"] {
        for e in
            std::fs::read_dir(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(dir)).unwrap()
        {
            let name = format!("{dir}/{}", e.unwrap().file_name().to_string_lossy());
            if !name.ends_with(".png") {
                assert!(
                    files.contains(&name.as_str()),
                    "{name} missing from the package"
                );
            }
        }
    }
    for f in &files {
        assert!(!f.starts_with("out/") && !f.starts_with("target/"), "{f}");
        assert!(
            !f.ends_with(".png") || ["docs/fig5-drmm.png", "docs/atlas-pa10.png"].contains(f),
            "{f}"
        );
        assert!(!f.ends_with(".npy") && !f.ends_with(".partial"), "{f}");
    }
}
