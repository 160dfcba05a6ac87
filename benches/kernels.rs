//! Criterion benches of the per-configuration kernels and of small maps per backend.
//! Run with `cargo bench`; figures measured on the development machine are in the README.
#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use drmap::engine::cpu::{CpuBackend, planar::evaluate_configs};
use drmap::engine::reference::{ReferenceBackend, evaluate};
use drmap::engine::{Job, Kind, Precision, Quantity, collect};
use drmap::model::planar::Robot;
use drmap::slice::Slice;
use std::hint::black_box;

fn paper_job(steps: usize) -> Job {
    let model = Robot::preset("paper").unwrap().model().unwrap();
    let q = Quantity::select(model.ranks(), &[Kind::Drmm], &[]).unwrap();
    Job::builder(model, Slice::paper(steps))
        .quantities(q)
        .build()
        .unwrap()
}

fn kernels(c: &mut Criterion) {
    let job = paper_job(64);
    let configs: Vec<Vec<f64>> = (0..1024).map(|i| job.slice.config(i * 4)).collect();
    let mut g = c.benchmark_group("kernel (paper arm, drmm_1..3)");
    g.throughput(Throughput::Elements(configs.len() as u64));
    g.bench_function("reference f64", |b| {
        b.iter(|| {
            configs
                .iter()
                .map(|q| evaluate(&job, q).unwrap()[1])
                .sum::<f64>()
        })
    });
    g.bench_function("cpu twin f32", |b| {
        b.iter(|| black_box(evaluate_configs::<f32>(&job, &configs).unwrap()))
    });
    g.bench_function("cpu twin f64", |b| {
        b.iter(|| black_box(evaluate_configs::<f64>(&job, &configs).unwrap()))
    });
    g.finish();
}

fn maps(c: &mut Criterion) {
    let job = paper_job(512);
    let mut g = c.benchmark_group("map 512² (paper slice, drmm_1..3, in memory)");
    g.throughput(Throughput::Elements(job.len()));
    g.sample_size(10);
    for precision in [Precision::F32, Precision::F64] {
        g.bench_function(format!("cpu {}", precision.name()), |b| {
            b.iter(|| collect(&mut CpuBackend { precision }, &job).unwrap())
        });
    }
    let small = paper_job(64);
    g.throughput(Throughput::Elements(small.len()));
    g.bench_function("reference 64²", |b| {
        b.iter(|| collect(&mut ReferenceBackend, &small).unwrap())
    });
    g.finish();
}

criterion_group!(benches, kernels, maps);
criterion_main!(benches);
