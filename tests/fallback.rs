//! A GPU lost mid-map under `--backend auto`: the remaining tiles come from the CPU fast path,
//! the maps are the two backends' values tile for tile, and map.json says which came from where.
//! The loss is injected (`GpuBackend::with_lost_device_after`) on the software GPU.

use drmap::engine::cpu::CpuBackend;
use drmap::engine::fallback::Fallback;
use drmap::engine::gpu::{GpuBackend, GpuContext, GpuSelect};
use drmap::engine::{Backend, Kind, Precision};
use drmap::export::map::MapMeta;
use drmap::export::pictures::read_map;
use drmap::model::planar::Robot;
use drmap::run::map::run_map;
use drmap::slice::Slice;
use drmap::testing::job;

fn gpu_or_skip() -> Option<GpuContext> {
    match GpuContext::new(&GpuSelect::default()) {
        Ok(ctx) => Some(ctx),
        Err(e @ drmap::Error::NoAdapter(_)) => {
            if std::env::var("DRMAP_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("DRMAP_REQUIRE_GPU=1 and {e}");
            }
            eprintln!("SKIP: no GPU adapter: {e}");
            None
        }
        Err(e) => panic!("the GPU adapter exists but failed: {e}"),
    }
}

/// Runs a map into a temporary folder and reads every map back.
fn map_with(backend: &mut dyn Backend, dir: &std::path::Path) -> (MapMeta, Vec<Vec<f64>>) {
    let job = job(
        Robot::preset("paper").unwrap(),
        Slice::paper(40),
        &[Kind::Drmm, Kind::Rmm],
        &[2],
    );
    let meta = run_map(backend, &job, dir, None, &mut |_, _| {}).unwrap();
    let maps = (0..meta.maps.len())
        .map(|k| read_map(dir, &meta, k).unwrap())
        .collect();
    (meta, maps)
}

#[test]
fn a_lost_gpu_finishes_on_the_cpu_and_map_json_says_where_each_tile_came_from() {
    let Some(ctx) = gpu_or_skip() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let tile = 300; // 1600 configurations: 6 tiles, the device lost after 2
    let gpu = || {
        GpuBackend::new(&ctx, Precision::F32)
            .unwrap()
            .with_tile_len(tile)
    };
    let cpu = || {
        Box::new(CpuBackend {
            precision: Precision::F32,
        })
    };
    let (_, on_gpu) = map_with(&mut gpu(), &tmp.path().join("gpu"));
    let (_, on_cpu) = map_with(
        &mut CpuBackend {
            precision: Precision::F32,
        },
        &tmp.path().join("cpu"),
    );
    let mut auto = Fallback::new(Box::new(gpu().with_lost_device_after(2)), cpu());
    let (meta, got) = map_with(&mut auto, &tmp.path().join("auto"));
    // The first two tiles are the GPU's values, the rest the CPU's, bit for bit.
    for (k, map) in got.iter().enumerate() {
        for (c, v) in map.iter().enumerate() {
            let want = if c < 2 * tile {
                on_gpu[k][c]
            } else {
                on_cpu[k][c]
            };
            assert!(
                v.to_bits() == want.to_bits() || (v.is_nan() && want.is_nan()),
                "map {k} cell {c}"
            );
        }
    }
    // GPU and CPU differ somewhere in f32, so the test sees which one each cell came from.
    assert!(
        on_gpu[0][..2 * tile]
            .iter()
            .zip(&on_cpu[0])
            .any(|(a, b)| a != b)
    );
    assert_eq!(meta.backend, "gpu,cpu");
    let sources = meta.sources.as_ref().expect("map.json names the sources");
    assert_eq!(sources.len(), 2);
    assert_eq!(
        (sources[0].backend.as_str(), sources[0].from, sources[0].to),
        ("gpu", 0, 600)
    );
    assert_eq!(
        (sources[1].backend.as_str(), sources[1].from, sources[1].to),
        ("cpu", 600, 1600)
    );
    let line = auto.fell_back().unwrap();
    assert!(
        line.contains("lost after 2 of 6 tiles") && line.contains("remaining 4"),
        "{line}"
    );
    assert_eq!(line.lines().count(), 1);
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("auto/map.json")).unwrap())
            .unwrap();
    assert_eq!(written["sources"][1]["from"], 600);

    // Without the fallback (`--backend gpu`) the loss is an error, and nothing is left behind.
    let dir = tmp.path().join("gpu-only");
    let job = job(
        Robot::preset("paper").unwrap(),
        Slice::paper(40),
        &[Kind::Drmm],
        &[2],
    );
    let mut lost = gpu().with_lost_device_after(1);
    let e = run_map(&mut lost, &job, &dir, None, &mut |_, _| {}).unwrap_err();
    assert!(matches!(e, drmap::Error::Device(_)), "{e}");
    assert!(!dir.exists());
    // A run that loses nothing says nothing and keeps one backend.
    let mut fine = Fallback::new(Box::new(gpu()), cpu());
    let (meta, _) = map_with(&mut fine, &tmp.path().join("fine"));
    assert!(fine.fell_back().is_none() && meta.sources.is_none() && meta.backend == "gpu");
}
