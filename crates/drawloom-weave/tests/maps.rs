//! Weave maps: hand-computed values, the pyramid's exactness, front/back consistency, and the
//! point query against the fractions.

use drawloom_weave::{Region, Side, ThreadKind, Weave, WeaveMaps, WeaveOptions};
use drawloom_wif::{Draft, Limits, Units, read_str};
use proptest::prelude::*;

fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

/// A lift-plan draft with one shaft per end, lifting ends by the drawdown directly.
fn draft_from_rows(rows: &[&str]) -> Draft {
    let ends = rows[0].len();
    let mut d = Draft::new(ends, rows.len(), ends as u32);
    d.threading = (1..=ends as u32).map(|s| vec![s]).collect();
    d.liftplan = Some(
        rows.iter()
            .map(|r| {
                r.chars()
                    .enumerate()
                    .filter(|(_, c)| *c == '#')
                    .map(|(i, _)| i as u32 + 1)
                    .collect::<Vec<_>>()
            })
            .collect(),
    );
    d
}

fn maps(rows: &[&str], options: &WeaveOptions) -> WeaveMaps {
    WeaveMaps::new(&Weave::from_draft(&draft_from_rows(rows), options))
}

fn grammar(m: &WeaveMaps, level: usize, side: Side) -> Vec<Vec<f32>> {
    let l = &m.levels()[level];
    (0..l.height)
        .map(|r| (0..l.width).map(|c| l.texel(side, c, r).warp).collect())
        .collect()
}

#[test]
fn plain_weave_with_gaps_by_hand() {
    let options = WeaveOptions {
        warp_thickness_ratio: Some(0.8),
        weft_thickness_ratio: Some(0.6),
        ..Default::default()
    };
    let m = maps(&["#.", ".#"], &options);
    let l0 = &m.levels()[0];
    let up = l0.texel(Side::Front, 0, 0);
    assert!(close(up.warp, 0.8, 1e-6) && close(up.weft, 0.12, 1e-6) && close(up.gap, 0.08, 1e-6));
    let back = l0.texel(Side::Back, 0, 0);
    assert!(close(back.warp, 0.32, 1e-6) && close(back.weft, 0.6, 1e-6));
    assert!(close(back.gap, 0.08, 1e-6));
    let top = &m.levels()[1];
    assert_eq!((top.width, top.height), (1, 1));
    let t = top.texel(Side::Front, 0, 0);
    assert!(close(t.warp, 0.56, 1e-6) && close(t.weft, 0.36, 1e-6) && close(t.gap, 0.08, 1e-6));
    // The default weft colour is undyed cotton; the colour map is fraction-weighted.
    let c = l0.texel(Side::Front, 0, 0).color();
    assert!(c.iter().all(|&v| v > 0.0 && v < 1.0));
}

#[test]
fn twill_pyramid_by_hand() {
    let m = maps(&["##..", ".##.", "..##", "#..#"], &WeaveOptions::default());
    assert_eq!(m.levels().len(), 3);
    assert_eq!(
        grammar(&m, 0, Side::Front),
        vec![
            vec![1.0, 1.0, 0.0, 0.0],
            vec![0.0, 1.0, 1.0, 0.0],
            vec![0.0, 0.0, 1.0, 1.0],
            vec![1.0, 0.0, 0.0, 1.0]
        ]
    );
    assert_eq!(
        grammar(&m, 1, Side::Front),
        vec![vec![0.75, 0.25], vec![0.25, 0.75]]
    );
    assert_eq!(
        grammar(&m, 1, Side::Back),
        vec![vec![0.25, 0.75], vec![0.75, 0.25]]
    );
    assert_eq!(grammar(&m, 2, Side::Front), vec![vec![0.5]]);
}

#[test]
fn satin_odd_size_pyramid_by_hand() {
    let m = maps(
        &["#....", "..#..", "....#", ".#...", "...#."],
        &WeaveOptions::default(),
    );
    let sizes: Vec<_> = m.levels().iter().map(|l| (l.width, l.height)).collect();
    assert_eq!(sizes, vec![(5, 5), (3, 3), (2, 2), (1, 1)]);
    let g1 = grammar(&m, 1, Side::Front);
    assert_eq!(g1[0], vec![0.25, 0.25, 0.0]);
    assert_eq!(g1[2][2], 0.0);
    let g2 = grammar(&m, 2, Side::Front);
    assert!(close(g2[0][0], 3.0 / 16.0, 1e-6));
    assert!(close(grammar(&m, 3, Side::Front)[0][0], 0.2, 1e-6));
}

#[test]
fn uneven_sett_is_area_weighted() {
    let text = "[WEAVING]\nShafts=2\nTreadles=0\nRising Shed=true\n[WARP]\nThreads=2\nUnits=Centimeters\n\
                Spacing=0.1\n[WEFT]\nThreads=1\nUnits=Centimeters\nSpacing=0.1\n[WARP SPACING]\n2=0.3\n\
                [THREADING]\n1=1\n2=2\n[LIFTPLAN]\n1=1\n";
    let read = read_str(text, &Limits::default()).unwrap();
    let m = WeaveMaps::new(&Weave::from_draft(&read.draft, &WeaveOptions::default()));
    let l1 = &m.levels()[1];
    assert_eq!((l1.width, l1.height), (1, 1));
    let t = l1.texel(Side::Front, 0, 0);
    // End 1 (1 mm, warp up) and end 2 (3 mm, weft up): a quarter warp, not a half.
    assert!(close(t.warp, 0.25, 1e-6), "{}", t.warp);
    assert!(close(t.weft, 0.75, 1e-6));
    assert!(close(m.width_mm(), 4.0, 1e-6));
}

#[test]
fn lookups_wrap_and_blend_levels() {
    let m = maps(&["##..", ".##.", "..##", "#..#"], &WeaveOptions::default());
    // Tiny footprint at a cell centre: that cell.
    assert!(close(
        m.lookup(Side::Front, 0.25, 0.25, 0.01).warp,
        1.0,
        1e-6
    ));
    assert!(close(
        m.lookup(Side::Front, 1.25, 0.25, 0.01).warp,
        0.0,
        1e-6
    ));
    // Wrapping: one repeat (2 mm) away is the same.
    let a = m.lookup(Side::Front, 0.3, 1.7, 0.2);
    let b = m.lookup(Side::Front, 0.3 + 2.0, 1.7 - 4.0, 0.2);
    assert!(close(a.warp, b.warp, 1e-5));
    // A footprint larger than the repeat: the mean.
    assert!(close(m.lookup(Side::Front, 0.7, 0.1, 50.0).warp, 0.5, 1e-6));
    // Anisotropic: a long footprint along the twill's diagonal stays warp-heavy there... and
    // a round one of the same size averages more.
    let along = m.lookup_aniso(Side::Front, 0.25, 0.25, [0.35, 0.35], [0.05, -0.05]);
    let round = m.lookup(Side::Front, 0.25, 0.25, 0.5);
    assert!(
        along.warp >= round.warp - 1e-6,
        "{} {}",
        along.warp,
        round.warp
    );
}

/// Spacings and thicknesses that leave gaps of uneven sizes between threads.
fn uneven_gaps() -> WeaveOptions {
    WeaveOptions {
        warp_spacing_mm: Some(0.8),
        weft_spacing_mm: Some(0.6),
        warp_thickness_ratio: Some(0.731),
        weft_thickness_ratio: Some(0.587),
        ..Default::default()
    }
}

/// The gap channel looked up alone is the whole lookup's gap, bit for bit: at every level
/// (cells and texels, and between two), round and long footprints (one probe to eight), both
/// sides, coordinates past the repeat and below zero, on a weave with gaps of uneven sizes.
#[test]
fn the_gap_alone_is_the_lookups_gap() {
    let options = uneven_gaps();
    let m = maps(
        &["##..#.", ".##..#", "#.##..", ".#.##.", "..#.##", "#..#.#"],
        &options,
    );
    let mut state = 12345u32;
    let mut unit = || {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        (state >> 8) as f32 / (1u32 << 24) as f32
    };
    let mut probes_seen = std::collections::BTreeSet::new();
    for k in 0..20_000 {
        let side = if k % 2 == 0 { Side::Front } else { Side::Back };
        let (x, y) = (unit() * 20.0 - 6.0, unit() * 20.0 - 6.0);
        // Radii from a hundredth of a cell to past the repeat, some eight times longer one way.
        let major = 0.01 * 500f32.powf(unit());
        let minor = major / (1.0 + 7.0 * unit() * unit());
        let angle = unit() * std::f32::consts::TAU;
        let (s, c) = angle.sin_cos();
        let (a, b) = ([major * c, major * s], [-minor * s, minor * c]);
        probes_seen.insert(((major / minor.max(major / 8.0)).ceil() as usize).clamp(1, 8));
        let whole = m.lookup_aniso(side, x, y, a, b).gap;
        let alone = m.gap_aniso(side, x, y, a, b);
        assert_eq!(
            alone.to_bits(),
            whole.to_bits(),
            "{side:?} ({x}, {y}) {a:?} {b:?}"
        );
    }
    assert!(probes_seen.len() >= 6, "{probes_seen:?}");
}

#[test]
fn point_query_regions_match_fractions() {
    let options = uneven_gaps();
    let m = maps(&["#..", ".#.", "..#"], &options);
    let n = 2500;
    for (i, j) in [(0, 0), (1, 0), (2, 1)] {
        for side in [Side::Front, Side::Back] {
            let (x0, y0) = (i as f32 * 0.8, j as f32 * 0.6);
            let (mut warp, mut weft, mut gap) = (0usize, 0usize, 0usize);
            for a in 0..n {
                for b in 0..n {
                    let x = x0 + (a as f32 + 0.5) / n as f32 * 0.8;
                    let y = y0 + (b as f32 + 0.5) / n as f32 * 0.6;
                    let q = m.query(side, x, y);
                    assert_eq!(q.cell, (i, j));
                    match q.visible.map(|v| v.kind) {
                        Some(ThreadKind::Warp) => warp += 1,
                        Some(ThreadKind::Weft) => weft += 1,
                        None => gap += 1,
                    }
                }
            }
            let total = (n * n) as f32;
            let t = m.levels()[0].texel(side, i, j);
            assert!((warp as f32 / total - t.warp).abs() < 1e-3, "{side:?} warp");
            assert!((weft as f32 / total - t.weft).abs() < 1e-3, "{side:?} weft");
            assert!((gap as f32 / total - t.gap).abs() < 1e-3, "{side:?} gap");
        }
    }
}

#[test]
fn point_query_floats() {
    // 5-end satin: on the front, picks float over 4 ends; ends are seen for one pick.
    let m = maps(
        &["#....", "..#..", "....#", ".#...", "...#."],
        &WeaveOptions::default(),
    );
    let q = m.query(Side::Front, 0.25, 0.25); // cell (0, 0): end up
    let v = q.visible.unwrap();
    let f = m.float_place(Side::Front, 0.25, 0.25).unwrap();
    assert_eq!(
        (q.region, v.kind, f.cells),
        (Region::TwoThreads, ThreadKind::Warp, 1)
    );
    assert!(close(f.along, 0.5, 1e-5) && close(v.across, 0.0, 1e-5));
    // Cell (1, 0): the pick floats over ends 1..4 (0-based), the float starting at end 1.
    let v = m.query(Side::Front, 0.5 + 0.125, 0.25).visible.unwrap();
    let f = m.float_place(Side::Front, 0.5 + 0.125, 0.25).unwrap();
    assert_eq!((v.kind, v.index, f.cells), (ThreadKind::Weft, 0, 4));
    assert!(close(f.along, 0.0625, 1e-4), "{}", f.along);
    assert!(f.dives_at_ends);
    // A float that crosses the edge of the repeat: pick 1 (0-based) is over ends 3, 4, 0, 1.
    let v = m.query(Side::Front, 0.25, 0.75).visible.unwrap();
    let f = m.float_place(Side::Front, 0.25, 0.75).unwrap();
    assert_eq!((v.kind, f.cells), (ThreadKind::Weft, 4));
    assert!(close(f.along, 0.625, 1e-4), "{}", f.along);
    // On the back the ends float.
    let v = m.query(Side::Back, 0.75, 0.25).visible.unwrap();
    let f = m.float_place(Side::Back, 0.75, 0.25).unwrap();
    assert_eq!((v.kind, f.cells), (ThreadKind::Warp, 4));
    // A float wherever a thread is seen, and none in a gap.
    for k in 0..400 {
        let (x, y) = ((k % 20) as f32 * 0.13, (k / 20) as f32 * 0.13);
        let seen = m.query(Side::Front, x, y).visible.is_some();
        assert_eq!(
            m.float_place(Side::Front, x, y).is_some(),
            seen,
            "({x}, {y})"
        );
    }
}

fn random_draft() -> impl Strategy<Value = Draft> {
    (1usize..11, 1usize..11, 1u32..5).prop_flat_map(|(ends, picks, shafts)| {
        (
            prop::collection::vec(0..=shafts, ends),
            prop::collection::vec(prop::collection::vec(1..=shafts, 0..3), picks),
            prop::collection::vec((0.02f64..0.3, 0.2f64..1.0), ends),
            prop::collection::vec((0.02f64..0.3, 0.2f64..1.0), picks),
        )
            .prop_map(move |(threading, lift, warp_geo, weft_geo)| {
                let mut d = Draft::new(ends, picks, shafts);
                d.threading = threading
                    .into_iter()
                    .map(|s| if s == 0 { vec![] } else { vec![s] })
                    .collect();
                d.liftplan = Some(lift.into());
                d.warp.units = Some(Units::Centimeters);
                d.weft.units = Some(Units::Centimeters);
                for (k, (s, r)) in warp_geo.into_iter().enumerate() {
                    d.warp.spacings[k] = Some(s);
                    d.warp.thicknesses[k] = Some(s * r);
                }
                for (k, (s, r)) in weft_geo.into_iter().enumerate() {
                    d.weft.spacings[k] = Some(s);
                    d.weft.thicknesses[k] = Some(s * r);
                }
                d
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn every_level_keeps_the_mean_and_the_sides_agree(d in random_draft()) {
        let m = WeaveMaps::new(&Weave::from_draft(&d, &WeaveOptions::default()));
        let last = m.levels().last().unwrap();
        prop_assert_eq!((last.width, last.height), (1, 1));
        for side in [Side::Front, Side::Back] {
            let base = m.levels()[0].mean(side);
            for l in m.levels() {
                let mean = l.mean(side);
                prop_assert!(close(mean.warp, base.warp, 1e-5), "{} {}", mean.warp, base.warp);
                prop_assert!(close(mean.weft, base.weft, 1e-5));
                prop_assert!(close(mean.gap, base.gap, 1e-5));
                prop_assert!(close(mean.warp_cross, base.warp_cross, 1e-5));
                prop_assert!(close(mean.weft_cross, base.weft_cross, 1e-5));
                for k in 0..3 {
                    prop_assert!(close(mean.warp_color[k], base.warp_color[k], 1e-5));
                    prop_assert!(close(mean.weft_color[k], base.weft_color[k], 1e-5));
                    prop_assert!(close(mean.cross_color[k], base.cross_color[k], 1e-5));
                }
            }
        }
        for l in m.levels() {
            for r in 0..l.height {
                for c in 0..l.width {
                    let f = l.texel(Side::Front, c, r);
                    let b = l.texel(Side::Back, c, r);
                    prop_assert!(close(f.gap, b.gap, 1e-5));
                    prop_assert!(close(f.warp + f.weft + f.gap, 1.0, 1e-5));
                    // Where the threads cross, each side shows what the other hides.
                    prop_assert!(close(f.warp - b.weft, b.warp - f.weft, 1e-5));
                    // Crossings: what the front shows on top, the back shows beneath.
                    prop_assert!(close(f.warp_cross, b.weft_cross, 1e-5));
                    prop_assert!(close(f.warp_cross + f.weft_cross, b.warp_cross + b.weft_cross, 1e-5));
                }
            }
        }
    }
}

/// The segment classes of every texel add up to what each population covers, at every level,
/// and the point query finds each segment where the texel says it is.
#[test]
fn segment_classes_add_up_and_match_the_point_query() {
    use drawloom_weave::{SEGMENTS, Segment};
    let options = WeaveOptions {
        warp_thickness_ratio: Some(0.8),
        weft_thickness_ratio: Some(0.7),
        ..Default::default()
    };
    let m = maps(&["##...", ".##..", "..##.", "...##", "#...#"], &options);
    for side in [Side::Front, Side::Back] {
        for level in 0..m.levels().len() {
            let l = &m.levels()[level];
            for r in 0..l.height {
                for c in 0..l.width {
                    let t = l.texel(side, c, r);
                    let sums = t.classes.map(|row| row.iter().sum::<f32>());
                    assert!(
                        close(sums[0], t.warp, 1e-5),
                        "{side:?} L{level}: {sums:?} vs {t:?}"
                    );
                    assert!(
                        close(sums[1], t.weft, 1e-5),
                        "{side:?} L{level}: {sums:?} vs {t:?}"
                    );
                }
            }
        }
        // Level 0 against the point query, over a fine grid of each cell.
        let l0 = &m.levels()[0];
        let n = 40;
        for r in 0..l0.height {
            for c in 0..l0.width {
                let mut found = [[0f32; SEGMENTS]; 2];
                let (w, h) = (l0.col_width[c], l0.row_height[r]);
                let (x0, y0) = (c as f32 * w, r as f32 * h);
                for a in 0..n {
                    for b in 0..n {
                        let x = x0 + (a as f32 + 0.5) / n as f32 * w;
                        let y = y0 + (b as f32 + 0.5) / n as f32 * h;
                        if let Some(v) = m.query(side, x, y).visible {
                            let p = usize::from(v.kind == ThreadKind::Weft);
                            found[p][v.segment as usize] += 1.0 / (n * n) as f32;
                        }
                    }
                }
                let t = l0.texel(side, c, r);
                for (p, (found, classes)) in found.iter().zip(&t.classes).enumerate() {
                    for s in [Segment::Rise, Segment::Flat, Segment::Dive, Segment::Dip] {
                        let k = s as usize;
                        assert!(
                            (found[k] - classes[k]).abs() < 0.03,
                            "{side:?} cell ({c}, {r}) pop {p} {s:?}: query {} vs texel {}",
                            found[k],
                            classes[k]
                        );
                    }
                }
            }
        }
    }
}
