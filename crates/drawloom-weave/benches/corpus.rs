//! Read the whole WIF corpus (`../shared/corpus/wif`) and derive every drawdown, on one core.
//!
//! `cargo bench -p drawloom-weave --bench corpus` prints the throughput, and, as a baseline
//! measured in the same run, the time to merely split the same bytes into lines and find each
//! line's `=` (the least any reader must do), so the figure can be compared across noisy runs.

#[path = "../../../tests/support/common.rs"]
mod common;

use std::hint::black_box;

use drawloom_weave::{Side, Weave, WeaveOptions};
use drawloom_wif::{Limits, read_bytes};

fn main() {
    let dir = common::corpus_dir();
    let paths = common::wif_files(&dir);
    if paths.is_empty() {
        println!("skipped: no corpus at {}", dir.display());
        return;
    }
    let data: Vec<Vec<u8>> = paths.iter().map(|p| std::fs::read(p).unwrap()).collect();
    let bytes: usize = data.iter().map(Vec::len).sum();
    let limits = Limits::default();
    let options = WeaveOptions::default();

    // For profiling: DRAWLOOM_PROFILE=read loops over the reader alone.
    if std::env::var("DRAWLOOM_PROFILE").as_deref() == Ok("read") {
        common::best_of(100, || {
            for d in &data {
                black_box(read_bytes(d, &limits).ok());
            }
        });
        return;
    }
    if std::env::var("DRAWLOOM_PROFILE").as_deref() == Ok("files") {
        let mut times: Vec<(f64, String)> = data
            .iter()
            .zip(&paths)
            .filter_map(|(d, p)| {
                let r = read_bytes(d, &limits).ok()?;
                let t = common::best_of(5, || {
                    black_box(Weave::from_draft(&r.draft, &options));
                });
                Some((
                    t * 1e3,
                    format!("{} ({}×{})", p.display(), r.draft.ends(), r.draft.picks()),
                ))
            })
            .collect();
        times.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (t, name) in times.iter().take(8) {
            println!("{t:7.3} ms  {name}");
        }
        println!("total {:.2} ms", times.iter().map(|t| t.0).sum::<f64>());
        return;
    }
    if std::env::var("DRAWLOOM_PROFILE").as_deref() == Ok("weave") {
        let drafts: Vec<_> = data
            .iter()
            .filter_map(|d| read_bytes(d, &limits).ok())
            .collect();
        common::best_of(100, || {
            for r in &drafts {
                black_box(Weave::from_draft(&r.draft, &options));
            }
        });
        return;
    }
    let read_and_weave = common::best_of(15, || {
        for d in &data {
            if let Ok(read) = read_bytes(d, &limits) {
                let w = Weave::from_draft(&read.draft, &options);
                black_box(w.warp_up(0, 0));
            }
        }
    });
    let read_only = common::best_of(15, || {
        for d in &data {
            black_box(read_bytes(d, &limits).ok());
        }
    });
    let floats = common::best_of(5, || {
        for d in &data {
            if let Ok(read) = read_bytes(d, &limits) {
                let w = Weave::from_draft(&read.draft, &options);
                black_box(w.longest_floats(Side::Front));
            }
        }
    });
    let baseline = common::best_of(15, || {
        let mut n = 0usize;
        for d in &data {
            let text = String::from_utf8_lossy(d);
            for line in text.lines() {
                n += line.find('=').unwrap_or(0);
            }
        }
        black_box(n);
    });
    let mb = bytes as f64 / 1e6;
    println!("corpus: {} files, {:.2} MB", data.len(), mb);
    println!(
        "read + drawdown:           {:7.2} ms  {:7.1} MB/s  ({:.1}× the line-split baseline)",
        read_and_weave * 1e3,
        mb / read_and_weave,
        read_and_weave / baseline
    );
    println!(
        "read only:                 {:7.2} ms  {:7.1} MB/s",
        read_only * 1e3,
        mb / read_only
    );
    println!(
        "read + drawdown + floats:  {:7.2} ms  {:7.1} MB/s",
        floats * 1e3,
        mb / floats
    );
    println!(
        "baseline (split lines):    {:7.2} ms  {:7.1} MB/s",
        baseline * 1e3,
        mb / baseline
    );
}
