//! Fuzz the WIF reader: any bytes must give a draft or an error, never a panic, a hang or an
//! allocation beyond the limits. A draft that loads is woven, written back and read again.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let limits = drawloom_wif::Limits {
        max_threads: 2_000,
        max_cells: 1 << 20,
        ..Default::default()
    };
    if let Ok(read) = drawloom_wif::read_bytes(data, &limits) {
        let weave = drawloom_weave::Weave::from_draft(&read.draft, &Default::default());
        let _ = weave.longest_floats(drawloom_weave::Side::Front);
        let text = drawloom_wif::write_wif(&read.draft);
        let again = drawloom_wif::read_str(&text, &limits).expect("a written draft reads back");
        assert_eq!(again.draft.ends(), read.draft.ends());
        assert_eq!(again.draft.picks(), read.draft.picks());
    }
});
