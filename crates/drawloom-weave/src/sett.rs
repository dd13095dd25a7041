//! The sett: how many ends and picks to the inch (or centimetre), and how thick the threads
//! are. A draft's own spacing is used where it is plausible; an override from the command
//! line or a scene file wins; an implausible one is replaced, with a warning that says why and
//! what is used instead.
//!
//! **Implausible**, for one set of threads (warp or weft):
//! - the known placeholder: `Spacing=0.0185` cm, which every draft of one large online archive
//!   carries whatever its cloth (54 ends per cm, with `Thickness=0.0213`, thicker than that);
//! - threads thicker than their spacing (by over 5 %), which no cloth can be;
//! - a spacing under 0.05 mm or over 25 mm (over 500 or under 1 end per inch).
//!
//! The fallback is 20 ends (or picks) per inch, a middle sett of hand weaving (8/2 cotton,
//! sport-weight wool), with threads 0.85 of their spacing: the sett at which the archive's
//! drafts look as their own programs draw them.

use drawloom_wif::Draft;

use crate::weave::WeaveOptions;

/// Millimetres to the inch.
pub const MM_PER_INCH: f64 = 25.4;

/// The sett a draft gets when its own is implausible, in threads per inch.
pub const FALLBACK_PER_INCH: f64 = 20.0;

/// Thread thickness over spacing with the fallback sett.
pub const FALLBACK_THICKNESS: f64 = 0.85;

/// The archive's placeholder spacing, in mm (`Spacing=0.0185` in centimetres).
const PLACEHOLDER_MM: f64 = 0.185;

/// What the user asks for: ends and picks per inch, and thickness as a share of spacing; each
/// overrides the draft.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SettOverrides {
    /// Ends per inch.
    pub epi: Option<f64>,
    /// Picks per inch.
    pub ppi: Option<f64>,
    /// Thread thickness, a fraction of the spacing in `(0, 1]`.
    pub thickness: Option<f64>,
}

/// The sett in use for a draft, and how it was chosen.
#[derive(Clone, Debug, PartialEq)]
pub struct Sett {
    /// What the weave is built with.
    pub options: WeaveOptions,
    /// Mean ends and picks per inch in use.
    pub epi: f64,
    /// Mean picks per inch in use.
    pub ppi: f64,
    /// Why a draft's own sett was not used, one line each.
    pub warnings: Vec<String>,
}

/// Which set of threads.
#[derive(Clone, Copy)]
enum Axis {
    Warp,
    Weft,
}

impl Axis {
    fn name(self) -> &'static str {
        match self {
            Axis::Warp => "ends",
            Axis::Weft => "picks",
        }
    }
}

/// Why a set's own spacing is implausible, if it is: `(mean spacing mm, reason)`.
fn implausible(draft: &Draft, axis: Axis) -> Option<(f64, String)> {
    let set = match axis {
        Axis::Warp => &draft.warp,
        Axis::Weft => &draft.weft,
    };
    let n = match axis {
        Axis::Warp => draft.ends(),
        Axis::Weft => draft.picks(),
    };
    let spacings: Vec<f64> = (0..n)
        .filter_map(|i| set.spacing_mm(i))
        .filter(|s| *s > 0.0)
        .collect();
    if spacings.is_empty() {
        return None;
    }
    let mean = spacings.iter().sum::<f64>() / spacings.len() as f64;
    let per_cm = 10.0 / mean;
    if spacings.iter().all(|s| (s - PLACEHOLDER_MM).abs() < 1e-6) {
        return Some((
            mean,
            format!(
                "its spacing, 0.0185 cm ({per_cm:.0} {} per cm), is the placeholder one online archive gives every draft",
                axis.name()
            ),
        ));
    }
    let thicker = (0..n)
        .filter(|&i| match (set.spacing_mm(i), set.thickness_mm(i)) {
            (Some(s), Some(t)) => s > 0.0 && t > 1.05 * s,
            _ => false,
        })
        .count();
    if thicker * 2 > n {
        return Some((
            mean,
            format!(
                "its threads are thicker than their spacing ({thicker} of {n} {})",
                axis.name()
            ),
        ));
    }
    if !(0.05..=25.0).contains(&mean) {
        return Some((
            mean,
            format!(
                "its spacing, {mean:.3} mm ({:.1} {} per inch), is outside any cloth's",
                MM_PER_INCH / mean,
                axis.name()
            ),
        ));
    }
    None
}

/// The mean spacing (mm) the weave will give a set, for reporting.
fn mean_spacing(draft: &Draft, axis: Axis, options: &WeaveOptions) -> f64 {
    let (set, n, forced) = match axis {
        Axis::Warp => (&draft.warp, draft.ends(), options.warp_spacing_mm),
        Axis::Weft => (&draft.weft, draft.picks(), options.weft_spacing_mm),
    };
    if let Some(s) = forced {
        return s;
    }
    if n == 0 {
        return options.default_spacing_mm;
    }
    (0..n)
        .map(|i| {
            set.spacing_mm(i)
                .filter(|&s| s > 0.0)
                .unwrap_or(options.default_spacing_mm)
        })
        .sum::<f64>()
        / n as f64
}

/// The sett for `draft` with `overrides`.
pub fn sett(draft: &Draft, overrides: &SettOverrides) -> Sett {
    let mut options = WeaveOptions::default();
    let mut warnings = Vec::new();
    let fallback_mm = MM_PER_INCH / FALLBACK_PER_INCH;
    for axis in [Axis::Warp, Axis::Weft] {
        let asked = match axis {
            Axis::Warp => overrides.epi,
            Axis::Weft => overrides.ppi,
        };
        let (spacing, ratio) = match axis {
            Axis::Warp => (
                &mut options.warp_spacing_mm,
                &mut options.warp_thickness_ratio,
            ),
            Axis::Weft => (
                &mut options.weft_spacing_mm,
                &mut options.weft_thickness_ratio,
            ),
        };
        if let Some(per_inch) = asked {
            *spacing = Some(MM_PER_INCH / per_inch);
        } else if let Some((_, why)) = implausible(draft, axis) {
            *spacing = Some(fallback_mm);
            *ratio = Some(FALLBACK_THICKNESS);
            warnings.push(format!(
                "the draft's sett is implausible: {why}; using {FALLBACK_PER_INCH} {} per inch \
                 ({:.1} per cm) with threads {FALLBACK_THICKNESS} of their spacing (set it with \
                 --{} or --{}-per-cm)",
                axis.name(),
                FALLBACK_PER_INCH / 2.54,
                match axis {
                    Axis::Warp => "epi",
                    Axis::Weft => "ppi",
                },
                axis.name(),
            ));
        }
        if let Some(t) = overrides.thickness {
            *ratio = Some(t);
        }
    }
    let epi = MM_PER_INCH / mean_spacing(draft, Axis::Warp, &options);
    let ppi = MM_PER_INCH / mean_spacing(draft, Axis::Weft, &options);
    Sett {
        options,
        epi,
        ppi,
        warnings,
    }
}

/// A density as weavers write it: whole numbers from 10 up, halves below (`24`, `12.5`).
pub fn as_weavers_write(per_unit: f64) -> String {
    if !per_unit.is_finite() {
        return "?".into();
    }
    if per_unit >= 10.0 {
        format!("{:.0}", per_unit.round())
    } else {
        let halves = (per_unit * 2.0).round() / 2.0;
        if halves.fract() == 0.0 {
            format!("{halves:.0}")
        } else {
            format!("{halves:.1}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use drawloom_wif::{Limits, read_str};

    fn draft(warp: &str, weft: &str) -> Draft {
        let text = format!(
            "[WIF]\nVersion=1.1\n[WEAVING]\nShafts=2\nTreadles=2\nRising Shed=true\n\
             [WARP]\nThreads=4\n{warp}\n[WEFT]\nThreads=4\n{weft}\n\
             [THREADING]\n1=1\n2=2\n3=1\n4=2\n[TIEUP]\n1=1\n2=2\n\
             [TREADLING]\n1=1\n2=2\n3=1\n4=2\n"
        );
        read_str(&text, &Limits::default()).unwrap().draft
    }

    #[test]
    fn the_archives_placeholder_is_replaced_with_a_warning() {
        let d = draft(
            "Units=Centimeters\nSpacing=0.0185\nThickness=0.0213",
            "Units=Centimeters\nSpacing=0.0185\nThickness=0.0213",
        );
        let s = sett(&d, &SettOverrides::default());
        assert_eq!(s.warnings.len(), 2, "{:?}", s.warnings);
        assert!(
            s.warnings[0].contains("placeholder") && s.warnings[0].contains("20 ends per inch")
        );
        assert!((s.epi - 20.0).abs() < 1e-9 && (s.ppi - 20.0).abs() < 1e-9);
        assert_eq!(s.options.warp_thickness_ratio, Some(FALLBACK_THICKNESS));
    }

    #[test]
    fn threads_thicker_than_their_spacing_are_implausible() {
        let d = draft(
            "Units=Centimeters\nSpacing=0.05\nThickness=0.08",
            "Units=Centimeters\nSpacing=0.05\nThickness=0.04",
        );
        let s = sett(&d, &SettOverrides::default());
        assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
        assert!(s.warnings[0].contains("thicker than their spacing"));
        assert!((s.epi - 20.0).abs() < 1e-9);
        assert!((s.ppi - 50.8).abs() < 1e-6, "{}", s.ppi);
    }

    #[test]
    fn a_plausible_sett_is_kept_and_overrides_win() {
        let d = draft(
            "Units=Inches\nSpacing=0.04\nThickness=0.03",
            "Units=Inches\nSpacing=0.05",
        );
        let s = sett(&d, &SettOverrides::default());
        assert!(s.warnings.is_empty());
        assert!((s.epi - 25.0).abs() < 1e-6 && (s.ppi - 20.0).abs() < 1e-6);
        let s = sett(
            &d,
            &SettOverrides {
                epi: Some(30.0),
                ppi: None,
                thickness: Some(0.7),
            },
        );
        assert!((s.epi - 30.0).abs() < 1e-9 && (s.ppi - 20.0).abs() < 1e-6);
        assert_eq!(s.options.warp_thickness_ratio, Some(0.7));
        assert_eq!(s.options.weft_thickness_ratio, Some(0.7));
        // Overrides replace an implausible sett without a warning.
        let bad = draft(
            "Units=Centimeters\nSpacing=0.0185",
            "Units=Centimeters\nSpacing=0.0185",
        );
        let s = sett(
            &bad,
            &SettOverrides {
                epi: Some(24.0),
                ppi: Some(24.0),
                thickness: None,
            },
        );
        assert!(s.warnings.is_empty());
    }

    #[test]
    fn densities_read_as_weavers_write_them() {
        assert_eq!(as_weavers_write(24.003), "24");
        assert_eq!(as_weavers_write(7.874), "8");
        assert_eq!(as_weavers_write(7.6), "7.5");
        assert_eq!(as_weavers_write(4.716981132075466), "4.5");
    }
}
