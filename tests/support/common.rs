//! Helpers shared by the crates' benchmarks and whole-program tests that read the real-file
//! corpus (included with `#[path]`, since each is its own binary; std only, so any crate can).

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::time::Instant;

/// Every `.wif` file below `dir`, in a stable order; none when `dir` is absent.
pub fn wif_files(dir: &Path) -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("wif")) {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, &mut out);
    out
}

/// The shared corpus of real WIF files, beside the checkout.
pub fn corpus_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/corpus/wif")
}

/// The fastest of `rounds` runs of `f`, in seconds.
pub fn best_of(rounds: usize, mut f: impl FnMut()) -> f64 {
    (0..rounds)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}
