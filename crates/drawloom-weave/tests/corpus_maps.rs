//! On the real corpus (`../shared/corpus/wif`, skipped where absent): with threads as thick as
//! their slots, level 0 of the maps is the drawdown, in the threads' colours, on both sides;
//! and every level keeps the mean.

#[path = "../../../tests/support/common.rs"]
mod common;

use drawloom_weave::{Side, Weave, WeaveMaps, WeaveOptions};
use drawloom_wif::{Limits, read_file};

#[test]
fn level0_is_the_drawdown_in_thread_colours() {
    let paths = common::wif_files(&common::corpus_dir());
    if paths.is_empty() {
        eprintln!("skipped: ../shared/corpus/wif is not here");
        return;
    }
    let options = WeaveOptions {
        warp_thickness_ratio: Some(1.0),
        weft_thickness_ratio: Some(1.0),
        ..Default::default()
    };
    let mut checked = 0;
    for path in &paths {
        let Ok(read) = read_file(path, &Limits::default()) else {
            continue;
        };
        if read.draft.ends() * read.draft.picks() > 400_000 {
            continue; // the large WarpEngine crackles: same code path, slower test
        }
        let weave = Weave::from_draft(&read.draft, &options);
        let maps = WeaveMaps::new(&weave);
        let l0 = &maps.levels()[0];
        for side in [Side::Front, Side::Back] {
            for j in 0..weave.picks() {
                for i in 0..weave.ends() {
                    let t = l0.texel(side, i, j);
                    let warp = weave.warp_on_top(side, i, j);
                    assert_eq!(
                        t.grammar(),
                        if warp { 1.0 } else { 0.0 },
                        "{}",
                        path.display()
                    );
                    assert_eq!(t.color(), weave.top_color(side, i, j), "{}", path.display());
                }
            }
            let base = l0.mean(side);
            let top = maps.levels().last().unwrap().mean(side);
            assert!((base.warp - top.warp).abs() < 1e-5, "{}", path.display());
        }
        checked += 1;
    }
    eprintln!("level 0 checked against the drawdown for {checked} corpus drafts");
    assert!(checked > 140);
}
