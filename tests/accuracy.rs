//! The accuracy contract (docs/accuracy.md) of the CPU fast path against the reference, and the paper's
//! reported peaks.

use drmap::engine::cpu::CpuBackend;
use drmap::engine::reference::ReferenceBackend;
use drmap::engine::{Job, Kind, Precision, collect};
use drmap::model::planar::Robot;
use drmap::slice::Slice;
use drmap::testing::{job, random_robot};
use rand::SeedableRng;

/// Worst relative error of `got` against `want` over cells where |want| > 1e-6 max|want|,
/// NaN required in the same cells.
fn worst_relative(want: &[f64], got: &[f64]) -> f64 {
    let max = want
        .iter()
        .filter(|x| x.is_finite())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let mut worst = 0.0f64;
    if max < 1e-12 {
        // A map that is zero but for rounding (Λⱼ of an arm without redundancy): must stay so.
        return got
            .iter()
            .filter(|x| x.is_finite())
            .fold(0.0f64, |m, x| m.max(x.abs()))
            / 1e-12;
    }
    for (w, g) in want.iter().zip(got) {
        assert_eq!(w.is_nan(), g.is_nan(), "NaN mismatch: {w} {g}");
        if w.is_finite() && w.abs() > 1e-6 * max {
            worst = worst.max(((g - w) / w).abs());
        }
    }
    worst
}

fn peak(map: &[f64]) -> usize {
    (0..map.len())
        .filter(|&i| map[i].is_finite())
        .max_by(|&a, &b| map[a].total_cmp(&map[b]))
        .unwrap()
}

#[test]
fn cpu_f64_matches_reference_on_random_arms_of_every_size() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    for n in 2..=8 {
        let robot = random_robot(&mut rng, n);
        let set: Vec<String> = (3..=n).map(|k| format!("q{k}={}-q2/{k}", 25 * k)).collect();
        let slice = Slice::parse(n, &["q1=-40:40:5".into(), "q2=5:170:9".into()], &set).unwrap();
        let job = job(robot, slice, &Kind::ALL, &[]);
        let want = collect(&mut ReferenceBackend, &job).unwrap();
        let got = collect(
            &mut CpuBackend {
                precision: Precision::F64,
            },
            &job,
        )
        .unwrap();
        for (q, qty) in job.quantities.iter().enumerate() {
            let e = worst_relative(&want[q], &got[q]);
            assert!(e <= 1e-9, "n={n} {}: relative error {e:e}", qty.name());
        }
    }
}

#[test]
fn cpu_f32_is_within_the_gpu_contract() {
    let robot = Robot::preset("paper").unwrap();
    let job = job(robot, Slice::paper(41), &Kind::ALL, &[]);
    let want = collect(&mut ReferenceBackend, &job).unwrap();
    let got = collect(
        &mut CpuBackend {
            precision: Precision::F32,
        },
        &job,
    )
    .unwrap();
    for (q, qty) in job.quantities.iter().enumerate() {
        let max = want[q].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let worst = want[q]
            .iter()
            .zip(&got[q])
            .map(|(w, g)| (w - g).abs())
            .fold(0.0, f64::max);
        // (the fold drops NaN: a NaN the reference lacks, or the reverse, fails here instead)
        let nan = want[q]
            .iter()
            .zip(&got[q])
            .position(|(w, g)| w.is_nan() != g.is_nan());
        assert!(nan.is_none(), "{}: NaN mismatch at {nan:?}", qty.name());
        assert!(worst <= 1e-3 * max, "{}: {worst:e} of {max:e}", qty.name());
    }
}

#[test]
fn paper_peaks_on_the_one_degree_grid() {
    // Paper §3.1: DRMM of link 2 peaks at (118°, 141°), RMM of link 2 at (90°, 90°).
    let robot = Robot::preset("paper").unwrap();
    let slice = Slice::paper(179);
    let job = job(robot, slice.clone(), &[Kind::Drmm, Kind::Rmm], &[2]);
    for maps in [
        collect(&mut ReferenceBackend, &job).unwrap(),
        collect(
            &mut CpuBackend {
                precision: Precision::F32,
            },
            &job,
        )
        .unwrap(),
    ] {
        assert_eq!(slice.coords(peak(&maps[0]) as u64), [118.0, 141.0]);
        assert_eq!(slice.coords(peak(&maps[1]) as u64), [90.0, 90.0]);
    }
    // The uniform-rod inertia moves the DRMM peak (docs/conventions.md#presets: about (144°, 149°)).
    let rod = job_of("paper-rod", &slice);
    let maps = collect(
        &mut CpuBackend {
            precision: Precision::F64,
        },
        &rod,
    )
    .unwrap();
    let at = slice.coords(peak(&maps[0]) as u64);
    assert!(
        (at[0] - 144.0).abs() <= 3.0 && (at[1] - 149.0).abs() <= 3.0,
        "{at:?}"
    );
}

fn job_of(preset: &str, slice: &Slice) -> Job {
    job(
        Robot::preset(preset).unwrap(),
        slice.clone(),
        &[Kind::Drmm],
        &[2],
    )
}

#[test]
fn stretched_arm_is_nan_in_every_backend() {
    let robot = Robot::preset("paper").unwrap();
    let slice = Slice::parse(
        4,
        &["q2=-10:10:3".into(), "q4=-10:10:3".into()],
        &["q1=-q2/2".into(), "q3=-(q2+q4)/2".into()],
    )
    .unwrap();
    let job = job(
        robot,
        slice,
        &[Kind::Drmm, Kind::Rmm, Kind::Drmsi, Kind::Reach, Kind::Manip],
        &[],
    );
    for maps in [
        collect(&mut ReferenceBackend, &job).unwrap(),
        collect(
            &mut CpuBackend {
                precision: Precision::F32,
            },
            &job,
        )
        .unwrap(),
        collect(
            &mut CpuBackend {
                precision: Precision::F64,
            },
            &job,
        )
        .unwrap(),
    ] {
        for (q, qty) in job.quantities.iter().enumerate() {
            let nans: Vec<usize> = (0..9).filter(|&c| maps[q][c].is_nan()).collect();
            let expected: &[usize] = if qty.kind == Kind::Manip { &[] } else { &[4] };
            assert_eq!(nans, expected, "{}", qty.name());
        }
    }
}

#[test]
fn cpu_maps_cut_into_odd_tiles_equal_one_tile_bit_for_bit() {
    use drmap::engine::{Backend, Block, tiles};
    let robot = Robot::preset("paper").unwrap();
    let slice = Slice::parse(
        4,
        &[
            "q2=1:179:13".into(),
            "q3=-40:40:7".into(),
            "q4=1:179:11".into(),
        ],
        &["q1=-q2/2".into()],
    )
    .unwrap();
    let job = job(robot, slice, &[Kind::Drmm, Kind::Reach, Kind::Drmsi], &[]);
    for precision in [Precision::F32, Precision::F64] {
        let run = |tile_len: usize| {
            let mut values: Vec<Vec<u64>> = vec![Vec::new(); job.quantities.len()];
            let mut backend = CpuBackend { precision };
            backend
                .run(&job, &tiles(job.len(), tile_len), &mut |tile, data| {
                    for (q, v) in values.iter_mut().enumerate() {
                        for c in 0..tile.len {
                            v.push(match data.block() {
                                Block::F32(d) => d[q * tile.len + c].to_bits() as u64,
                                Block::F64(d) => d[q * tile.len + c].to_bits(),
                            });
                        }
                    }
                    Ok(())
                })
                .unwrap();
            values
        };
        let whole = run(1 << 20);
        for tile_len in [1, 7, 37, 100] {
            assert!(
                run(tile_len) == whole,
                "{} tiles of {tile_len}",
                precision.name()
            );
        }
    }
}
