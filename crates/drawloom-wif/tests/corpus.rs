//! The real-file corpus in `../shared/corpus/wif`: every file loads (with warnings) or fails
//! with a clear error; the deliberately broken `bad_wif/` fixtures fail, the rest load. None
//! panics or takes more than a second. Skipped, with a message, where the corpus is absent.

use std::path::Path;
use std::time::{Duration, Instant};

use drawloom_wif::{Limits, read_file};

#[path = "../../../tests/support/common.rs"]
mod common;

#[test]
fn every_corpus_file_loads_or_fails_clearly() {
    let dir = common::corpus_dir();
    if !dir.is_dir() {
        eprintln!("skipped: ../shared/corpus/wif is not here");
        return;
    }
    let files = common::wif_files(&dir);
    assert!(files.len() >= 200, "found only {} files", files.len());
    let (mut clean, mut warned, mut failed) = (0, 0, 0);
    let mut wrong = Vec::new();
    for path in &files {
        let rel = path
            .strip_prefix(&dir)
            .unwrap_or(path)
            .display()
            .to_string();
        let expect_failure = rel.contains("/bad_wif/");
        let start = Instant::now();
        let result = std::panic::catch_unwind(|| read_file(path, &Limits::default()));
        let took = start.elapsed();
        assert!(took < Duration::from_secs(1), "{rel} took {took:?}");
        match result {
            Err(_) => wrong.push(format!("{rel}: PANIC")),
            Ok(Ok(read)) => {
                if read.warnings.is_empty() {
                    clean += 1;
                } else {
                    warned += 1;
                }
                for w in &read.warnings {
                    assert!(!w.message.is_empty());
                }
                if expect_failure {
                    wrong.push(format!("{rel}: loaded, but it is a broken fixture"));
                }
                let d = &read.draft;
                assert_eq!(d.threading.len(), d.ends(), "{rel}");
                assert!(d.ends() > 0 && d.picks() > 0, "{rel}");
            }
            Ok(Err(e)) => {
                failed += 1;
                let msg = e.to_string();
                assert!(msg.contains(&path.display().to_string()), "{msg}");
                assert!(e.line > 0 || !e.message.is_empty());
                eprintln!("fails (as it should: {expect_failure}): {msg}");
                if !expect_failure {
                    wrong.push(format!("{rel}: {msg}"));
                }
            }
        }
    }
    eprintln!(
        "corpus: {} files: {clean} load cleanly, {warned} load with warnings, {failed} fail",
        files.len()
    );
    assert!(
        wrong.is_empty(),
        "unexpected outcomes:\n{}",
        wrong.join("\n")
    );
}

/// Inputs the fuzzer once broke the reader with (`tests/fixtures/fuzz/read_wif`): each reads or fails
/// cleanly under the fuzzer's tight limits, and what reads writes back and reads again.
#[test]
fn fuzz_regressions() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/fuzz/read_wif");
    let limits = Limits {
        max_threads: 2_000,
        max_cells: 1 << 20,
        ..Limits::default()
    };
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap().flatten() {
        let bytes = std::fs::read(entry.path()).unwrap();
        if let Ok(read) = drawloom_wif::read_bytes(&bytes, &limits) {
            let text = drawloom_wif::write_wif(&read.draft);
            drawloom_wif::read_str(&text, &limits).unwrap();
        }
        n += 1;
    }
    assert!(n > 0);
}
