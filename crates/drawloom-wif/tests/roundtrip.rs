//! Round trip: random drafts written as WIF and read back are equal to themselves.

use drawloom_wif::{
    ColorTable, Draft, Lifting, Limits, Text, ThreadSet, Units, read_str, write_wif,
};
use proptest::collection::vec;
use proptest::option;
use proptest::prelude::*;

fn text_value() -> impl Strategy<Value = String> {
    // Text may hold `;`, `#` and `=`: none of them may be eaten by the reader.
    "[A-Za-z0-9][A-Za-z0-9 ;#=,.'éü]{0,16}[A-Za-z0-9]"
}

fn shaft_set(shafts: u32) -> impl Strategy<Value = Vec<u32>> {
    vec(1..=shafts, 0..3).prop_map(|mut v| {
        v.sort_unstable();
        v.dedup();
        v
    })
}

fn units() -> impl Strategy<Value = Option<Units>> {
    option::of(prop_oneof![
        Just(Units::Centimeters),
        Just(Units::Inches),
        Just(Units::Decipoints)
    ])
}

fn measure() -> impl Strategy<Value = Option<f64>> {
    option::of(0.01f64..3.0)
}

fn thread_set(count: usize, colors: usize) -> impl Strategy<Value = ThreadSet> {
    let color = move || {
        if colors == 0 {
            Just(None).boxed()
        } else {
            option::of(1..=colors as u32).boxed()
        }
    };
    (
        (color(), units(), measure(), measure()),
        (
            option::of(1u32..5),
            option::of(1u32..5),
            option::of(33u8..127),
            option::of(1u32..4),
        ),
        (
            vec(color(), count),
            vec(measure(), count),
            vec(measure(), count),
        ),
        (
            vec(option::of(1u32..4), count),
            vec(option::of(1u32..4), count),
            vec(option::of(1u32..4), count),
        ),
        (option::of(1u32..9), vec(option::of(33u8..127), 0..4)),
    )
        .prop_map(move |(a, b, c, d, e)| {
            let mut symbol_table = e.1;
            while symbol_table.last() == Some(&None) {
                symbol_table.pop();
            }
            ThreadSet {
                count,
                color: a.0,
                units: a.1,
                spacing: a.2,
                thickness: a.3,
                spacing_zoom: b.0,
                thickness_zoom: b.1,
                symbol: b.2,
                symbol_number: b.3,
                colors: c.0,
                spacings: c.1,
                thicknesses: c.2,
                spacing_zooms: d.0,
                thickness_zooms: d.1,
                symbols: d.2,
                symbol_entries: e.0,
                symbol_table,
            }
        })
}

fn color_table() -> impl Strategy<Value = Option<ColorTable>> {
    option::of(
        (
            prop_oneof![Just(255u32), Just(999), Just(65535)],
            1usize..6,
            0u32..4,
        )
            .prop_flat_map(|(max, n, extra)| {
                vec(option::of([0..=max, 0..=max, 0..=max]), n).prop_map(move |mut rows| {
                    let last = rows.len() - 1;
                    rows[last] = Some(rows[last].unwrap_or([max, 0, max]));
                    ColorTable {
                        entries: rows.len() as u32 + extra,
                        range: (0, max),
                        rows,
                    }
                })
            }),
    )
}

fn draft() -> impl Strategy<Value = Draft> {
    (
        1usize..10,
        1usize..10,
        1u32..7,
        1u32..6,
        any::<bool>(),
        color_table(),
    )
        .prop_flat_map(|(ends, picks, shafts, treadles, use_liftplan, colors)| {
            let ncolors = colors.as_ref().map_or(0, |c| c.rows.len());
            // A colour index must name a row that exists.
            let valid = colors.clone();
            let fix = move |set: &mut ThreadSet| {
                let ok = |c: Option<u32>| c.filter(|&i| valid.as_ref().is_some_and(|t| t.has(i)));
                set.color = ok(set.color);
                for c in &mut set.colors {
                    *c = ok(*c);
                }
            };
            (
                (
                    Just(ends),
                    Just(picks),
                    Just(shafts),
                    Just(use_liftplan),
                    Just(colors),
                ),
                vec(shaft_set(shafts), ends),
                vec(shaft_set(shafts), treadles as usize),
                vec(
                    vec(1..=treadles, 0..3).prop_map(|mut v| {
                        v.sort_unstable();
                        v.dedup();
                        v
                    }),
                    picks,
                ),
                vec(shaft_set(shafts), picks),
                (thread_set(ends, ncolors), thread_set(picks, ncolors)),
                (
                    any::<bool>(),
                    option::of(text_value()),
                    option::of(text_value()),
                    option::of(text_value()),
                    vec(text_value(), 0..3),
                    option::of(text_value()),
                ),
            )
                .prop_map(
                    move |(
                        head,
                        threading,
                        tieup,
                        treadling,
                        liftplan,
                        (mut warp, mut weft),
                        t,
                    )| {
                        let (ends, picks, shafts, use_liftplan, colors) = head;
                        fix(&mut warp);
                        fix(&mut weft);
                        let mut d = Draft::new(ends, picks, shafts);
                        d.rising_shed = t.0;
                        d.text = Text {
                            title: t.1,
                            author: t.2,
                            email: t.3,
                            ..Text::default()
                        };
                        d.notes = t.4;
                        d.source_program = t.5;
                        d.colors = colors;
                        d.warp = warp;
                        d.weft = weft;
                        d.threading = threading.into();
                        if use_liftplan {
                            d.liftplan = Some(liftplan.into());
                        } else {
                            d.lifting = Lifting::TieupTreadling;
                            d.liftplan = None;
                            d.treadles = tieup.len() as u32;
                            d.tieup = tieup.into();
                            d.treadling = Some(treadling.into());
                        }
                        d
                    },
                )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn written_drafts_read_back_equal(d in draft()) {
        let text = write_wif(&d);
        let back = read_str(&text, &Limits::default()).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&back.draft, &d, "{}", text);
    }
}
