//! `drmap check`: a backend against the reference on the same slice (docs/accuracy.md).

use super::Output;
use super::select::{BackendArgs, JobArgs};
use drmap::run::check::coarsen;
use drmap::run::verify::against_reference;

/// Arguments of `drmap check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    #[command(flatten)]
    pub job: JobArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    /// The reference is slow: grids larger than this are checked on a coarser grid of the same range.
    #[arg(long, default_value_t = 40_000)]
    pub max_reference: u64,
    #[command(flatten)]
    pub output: Output,
}

/// Runs `drmap check`; fails when any map is beyond the contract.
pub fn run(args: CheckArgs) -> anyhow::Result<()> {
    let mut job = args.job.job()?;
    let full = job.len();
    job.slice = coarsen(&job.slice, args.max_reference);
    if job.len() < full {
        args.output.note(&format!(
            "checking on a {} grid ({} of {} configurations)",
            job.slice
                .dims()
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join("×"),
            job.len(),
            full
        ));
    }
    let mut backend = args.backend.open(&job, &mut |m| args.output.note(&m))?;
    let info = backend.info();
    let results = against_reference(backend.as_mut(), &job)?;
    if args.output.json {
        let out = serde_json::json!({ "backend": info, "cells": job.len(), "maps": results });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else if !args.output.quiet {
        println!(
            "{} ({}, {}) against the reference",
            info.backend,
            info.adapter,
            info.precision.name()
        );
        println!(
            "{:<12} {:>12} {:>12} {:>12} {:>10} {:>6}  result",
            "map", "max|ref|", "max|Δ|", "max rel", "NaN diff", "peak"
        );
        for c in &results {
            println!(
                "{:<12} {:>12.4e} {:>12.3e} {:>12.3e} {:>10} {:>6}  {}",
                c.name,
                c.max_reference,
                c.max_abs_error,
                c.max_rel_error,
                c.nan_mismatches,
                if c.peak_agrees { "same" } else { "moved" },
                if c.pass { "ok" } else { "FAIL" }
            );
        }
    }
    let failed: Vec<&str> = results
        .iter()
        .filter(|c| !c.pass)
        .map(|c| c.name.as_str())
        .collect();
    if !failed.is_empty() {
        return Err(drmap::Error::Accuracy(format!(
            "{} beyond the accuracy contract (docs/accuracy.md) for {}",
            info.backend,
            failed.join(", ")
        ))
        .into());
    }
    Ok(())
}
