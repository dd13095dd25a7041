//! Every parameter of the cloth model, with its default and where it comes from in the paper.
//!
//! The rows marked *yarn* belong to each yarn: the warp and the weft may be spun from different
//! fibres ([`Yarn`]). `tau = 2` sets both yarns, `warp.tau = 2` or `weft.tau = 2` one; `yarn`,
//! `warp` and `weft` take a preset (`cotton`, `linen`, `silk`, `wool`, `polyester`), whose
//! values and their published sources are at [`Yarn::preset`]. Per thread colour the yarn is
//! the same: a draft's colours would need a yarn each, and the weave maps' class weights are
//! kept per population (warp or weft), so a third yarn has no class tables of its own.
//!
//! The table below is also what `drawloom params` prints (`PARAMETER_TABLE`): one text for
//! both.
//!
#![doc = include_str!("params_table.md")]

/// Every parameter as a Markdown table: name, default, range, meaning and the paper's place.
/// The module's documentation is this text, and `drawloom params` prints it.
pub const PARAMETER_TABLE: &str = include_str!("params_table.md");

/// One row of [`PARAMETER_TABLE`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParamRow {
    /// The name [`ClothParams::set`] takes.
    pub name: &'static str,
    /// Whether it is a yarn's (also as `warp.NAME` and `weft.NAME`).
    pub yarn: bool,
    /// The default, as written.
    pub default: &'static str,
    /// The values it takes.
    pub range: &'static str,
    /// What it does.
    pub meaning: &'static str,
    /// Where the paper has it.
    pub paper: &'static str,
}

/// The rows of [`PARAMETER_TABLE`], in its order.
pub fn parameter_rows() -> Vec<ParamRow> {
    PARAMETER_TABLE
        .lines()
        .skip(2)
        .filter_map(|line| {
            let cells: Vec<&str> = line
                .trim()
                .trim_matches('|')
                .split(" | ")
                .map(str::trim)
                .collect();
            let [name, default, range, meaning, paper] = cells[..] else {
                return None;
            };
            let yarn = name.contains("(*yarn*)");
            let name = name.split('`').nth(1)?;
            Some(ParamRow {
                name,
                yarn,
                default,
                range,
                meaning,
                paper,
            })
        })
        .collect()
}

/// S or Z twist: the direction the fibres lean, seen along the yarn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Twist {
    /// Fibres lean like the middle of an `S`.
    S,
    /// Fibres lean like the middle of a `Z`.
    Z,
}

/// The parameters of one yarn: what the warp, or the weft, is spun from. See the module
/// documentation for each one, and [`Yarn::preset`] for the fibres measured in the literature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Yarn {
    /// Normal-incidence specular reflectance of the yarn.
    pub specular: f32,
    /// How much the specular reflectance takes the thread colour.
    pub specular_tint: f32,
    /// Fibre angle to the yarn axis, degrees (0 for untwisted filament).
    pub twist_angle_deg: f32,
    /// Twist direction.
    pub twist: Twist,
    /// Facet spread about a fibre, radians.
    pub fibre_sigma: f32,
    /// Flatness of the yarn cross-section.
    pub flatness: f32,
    /// Optical thickness `τ`.
    pub tau: f32,
    /// Fibre density `ρ`.
    pub density: f32,
}

impl Default for Yarn {
    fn default() -> Self {
        Yarn {
            specular: 0.2,
            specular_tint: 1.0,
            twist_angle_deg: 25.0,
            twist: Twist::Z,
            fibre_sigma: 0.15,
            flatness: 0.6,
            tau: 1.0,
            density: 1.2,
        }
    }
}

/// Parameters of a cloth material: its two yarns and the weave's own. See the module
/// documentation for each one.
#[derive(Clone, Debug, PartialEq)]
pub struct ClothParams {
    /// The warp's yarn.
    pub warp: Yarn,
    /// The weft's yarn.
    pub weft: Yarn,
    /// The angle (degrees) at which a float dives under the crossing thread.
    pub crimp_deg: f32,
    /// How far the warp lies below the weft, in mean thread thicknesses.
    pub warp_depth: f32,
    /// Depth of the shadow mask.
    pub shadow: f32,
    /// Forward Henyey–Greenstein asymmetry.
    pub hg_g1: f32,
    /// Backward Henyey–Greenstein asymmetry.
    pub hg_g2: f32,
    /// Forward lobe weight.
    pub hg_w: f32,
    /// Stray fibre reflection coefficient `k_r`.
    pub fibre_kr: f32,
    /// Stray fibres per mm².
    pub fibre_density: f32,
    /// Stray fibre length, mm.
    pub fibre_length_mm: f32,
    /// Stray fibre width, mm.
    pub fibre_width_mm: f32,
    /// Cloth thickness over the mean thread thickness.
    pub thickness_scale: f32,
    /// Footprint radius (cells) below which only the close-up model is used.
    pub near_cells: f32,
    /// Footprint radius (cells) above which only the distant model is used.
    pub far_cells: f32,
    /// Seed of the stray fibres' hash.
    pub seed: u32,
}

impl Default for ClothParams {
    fn default() -> Self {
        ClothParams {
            warp: Yarn::default(),
            weft: Yarn::default(),
            crimp_deg: 30.0,
            warp_depth: 0.25,
            shadow: 0.5,
            hg_g1: 0.05,
            hg_g2: -0.05,
            hg_w: 0.2,
            fibre_kr: 0.6,
            fibre_density: 4.0,
            fibre_length_mm: 0.8,
            fibre_width_mm: 0.012,
            thickness_scale: 1.0,
            near_cells: 0.5,
            far_cells: 2.0,
            seed: 0,
        }
    }
}

/// `value` as a finite number for parameter `name`.
fn parse_number(name: &str, value: &str) -> Result<f32, ParamError> {
    value
        .trim()
        .parse::<f32>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| ParamError::BadValue {
            name: name.to_string(),
            value: value.to_string(),
            expected: "a number",
        })
}

/// Refuse `value` of parameter `name` outside `[lo, hi]` (`range` in words).
fn in_range(
    name: &str,
    value: f32,
    lo: f32,
    hi: f32,
    range: &'static str,
) -> Result<(), ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            name: name.to_string(),
            value,
            range,
        })
    }
}

/// A parameter that cannot be used.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamError {
    /// A value outside the parameter's range.
    OutOfRange {
        /// The parameter's name (`tau`, or `warp.tau` for one yarn's).
        name: String,
        /// Its value.
        value: f32,
        /// The range it must lie in.
        range: &'static str,
    },
    /// No parameter has this name.
    Unknown {
        /// The name given.
        name: String,
    },
    /// The value does not parse.
    BadValue {
        /// The parameter's name.
        name: String,
        /// The value given.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
}

impl std::fmt::Display for ParamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamError::OutOfRange { name, value, range } => {
                write!(f, "{name} = {value} is outside {range}")
            }
            ParamError::Unknown { name } => write!(
                f,
                "unknown cloth parameter {name:?} (known: {}; a yarn's own as warp.NAME or \
                 weft.NAME for {}; presets for yarn, warp or weft: {})",
                ClothParams::NAMES.join(", "),
                Yarn::NAMES.join(", "),
                Yarn::PRESETS.join(", ")
            ),
            ParamError::BadValue {
                name,
                value,
                expected,
            } => write!(f, "{name} = {value:?}: expected {expected}"),
        }
    }
}

impl std::error::Error for ParamError {}

impl ClothParams {
    /// Check every parameter's range.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.warp.validate("warp.")?;
        self.weft.validate("weft.")?;
        let check = |name: &str, value, lo, hi, range| in_range(name, value, lo, hi, range);
        check("crimp_deg", self.crimp_deg, 0.0, 70.0, "[0, 70] degrees")?;
        check("warp_depth", self.warp_depth, 0.0, 2.0, "[0, 2]")?;
        check("shadow", self.shadow, 0.0, 1.0, "[0, 1]")?;
        check("hg_g1", self.hg_g1, 0.0, 0.99, "[0, 0.99]")?;
        check("hg_g2", self.hg_g2, -0.99, 0.0, "[-0.99, 0]")?;
        check("hg_w", self.hg_w, 0.0, 1.0, "[0, 1]")?;
        check("fibre_kr", self.fibre_kr, 0.0, 1.0, "[0, 1]")?;
        check(
            "fibre_density",
            self.fibre_density,
            0.0,
            1000.0,
            "[0, 1000] per mm²",
        )?;
        check(
            "fibre_length_mm",
            self.fibre_length_mm,
            0.0,
            10.0,
            "[0, 10] mm",
        )?;
        check(
            "fibre_width_mm",
            self.fibre_width_mm,
            0.0,
            0.5,
            "[0, 0.5] mm",
        )?;
        check(
            "thickness_scale",
            self.thickness_scale,
            0.0,
            10.0,
            "[0, 10]",
        )?;
        check("near_cells", self.near_cells, 0.0, 100.0, "[0, 100]")?;
        check(
            "far_cells",
            self.far_cells,
            self.near_cells,
            1000.0,
            "[near_cells, 1000]",
        )?;
        Ok(())
    }

    /// The yarn of population `pop` (0 warp, 1 weft).
    #[inline]
    pub fn yarn(&self, pop: usize) -> &Yarn {
        if pop == 0 { &self.warp } else { &self.weft }
    }

    /// Every parameter's name, as [`ClothParams::set`] takes them: the weave's own, the
    /// yarn parameters for both yarns ([`Yarn::NAMES`], also as `warp.NAME` and `weft.NAME`
    /// for one), and `yarn`, `warp`, `weft`, which take a preset ([`Yarn::PRESETS`]).
    pub const NAMES: [&'static str; 25] = [
        "yarn",
        "warp",
        "weft",
        "specular",
        "specular_tint",
        "twist_angle_deg",
        "twist",
        "fibre_sigma",
        "flatness",
        "tau",
        "density",
        "crimp_deg",
        "warp_depth",
        "shadow",
        "hg_g1",
        "hg_g2",
        "hg_w",
        "fibre_kr",
        "fibre_density",
        "fibre_length_mm",
        "fibre_width_mm",
        "thickness_scale",
        "near_cells",
        "far_cells",
        "seed",
    ];

    /// Set a parameter by name from text: `yarn`, `warp` or `weft` to a preset
    /// ([`Yarn::PRESETS`]); a yarn parameter for both yarns (`tau`) or one (`warp.tau`); or
    /// one of the weave's own. `twist` takes `S` or `Z`, `seed` a whole number, the rest
    /// numbers. Ranges are checked by [`ClothParams::validate`]. A preset replaces every
    /// parameter of its yarn, so give it before the parameters it is to keep.
    pub fn set(&mut self, name: &str, value: &str) -> Result<(), ParamError> {
        let v = value.trim();
        let preset = || {
            Yarn::preset(v).ok_or_else(|| ParamError::BadValue {
                name: name.to_string(),
                value: value.to_string(),
                expected: "a yarn preset: cotton, linen, silk, wool or polyester",
            })
        };
        match name {
            "yarn" => {
                let y = preset()?;
                self.warp = y;
                self.weft = y;
                return Ok(());
            }
            "warp" => {
                self.warp = preset()?;
                return Ok(());
            }
            "weft" => {
                self.weft = preset()?;
                return Ok(());
            }
            _ => {}
        }
        if let Some(rest) = name.strip_prefix("warp.") {
            return match self.warp.set(rest, value)? {
                true => Ok(()),
                false => Err(ParamError::Unknown {
                    name: name.to_string(),
                }),
            };
        }
        if let Some(rest) = name.strip_prefix("weft.") {
            return match self.weft.set(rest, value)? {
                true => Ok(()),
                false => Err(ParamError::Unknown {
                    name: name.to_string(),
                }),
            };
        }
        let mut both = self.warp;
        if both.set(name, value)? {
            self.weft.set(name, value)?;
            self.warp = both;
            return Ok(());
        }
        let number = || parse_number(name, value);
        match name {
            "crimp_deg" => self.crimp_deg = number()?,
            "warp_depth" => self.warp_depth = number()?,
            "shadow" => self.shadow = number()?,
            "hg_g1" => self.hg_g1 = number()?,
            "hg_g2" => self.hg_g2 = number()?,
            "hg_w" => self.hg_w = number()?,
            "fibre_kr" => self.fibre_kr = number()?,
            "fibre_density" => self.fibre_density = number()?,
            "fibre_length_mm" => self.fibre_length_mm = number()?,
            "fibre_width_mm" => self.fibre_width_mm = number()?,
            "thickness_scale" => self.thickness_scale = number()?,
            "near_cells" => self.near_cells = number()?,
            "far_cells" => self.far_cells = number()?,
            "seed" => {
                self.seed = v.parse::<u32>().map_err(|_| ParamError::BadValue {
                    name: name.to_string(),
                    value: value.to_string(),
                    expected: "a whole number",
                })?
            }
            _ => {
                return Err(ParamError::Unknown {
                    name: name.to_string(),
                });
            }
        }
        Ok(())
    }
}

impl Yarn {
    /// The yarn parameters' names.
    pub const NAMES: [&'static str; 8] = [
        "specular",
        "specular_tint",
        "twist_angle_deg",
        "twist",
        "fibre_sigma",
        "flatness",
        "tau",
        "density",
    ];

    /// The presets [`Yarn::preset`] knows.
    pub const PRESETS: [&'static str; 5] = ["cotton", "linen", "silk", "wool", "polyester"];

    /// A yarn of a common fibre, from published fits of cloth models to measured fabrics.
    ///
    /// Sources:
    /// - **\[IM12\]** P. Irawan, S. Marschner, "Specular reflection from woven cloth", ACM TOG
    ///   31(1), 2012: the fitted yarn tables of their six fabrics (cotton denim and twill,
    ///   wool gabardine, silk charmeuse and shantung, polyester lining), as distributed with
    ///   Mitsuba 0.6 and LuxCoreRender. Their fibre twist angle `ψ`: ±30° for the spun cotton
    ///   and wool (of opposite signs), 0° for the filament silk and polyester.
    /// - **\[S13\]** I. Sadeghi, O. Bisker, J. De Deken, H. W. Jensen, "A practical
    ///   microcylinder appearance model for cloth rendering", ACM TOG 32(2), 2013, Table 2,
    ///   fitted to their gonioreflectometer measurements: refractive index `η` (linen 1.46,
    ///   silk 1.345, polyester 1.539) and specular lobe width `γ_s` (linen 12°, silk filament
    ///   5°, polyester filament 2.5°; twisted threads 18° silk, 30° polyester); linen's
    ///   thread tangent offsets ±25°.
    /// - **\[MH08\]** W. E. Morton, J. W. S. Hearle, "Physical properties of textile fibres",
    ///   4th ed., 2008: the refractive index of wool keratin, about 1.55.
    ///
    /// How they map onto this model:
    /// - `specular` is five single-interface reflectances `((η − 1)/(η + 1))²` (a yarn shows
    ///   several fibre surfaces; five keeps the default's 0.2 for `η` 1.55): linen and cotton
    ///   0.175 (\[S13\] `η` 1.46, cotton being cellulose like linen), silk 0.109, polyester
    ///   0.226 (\[S13\]), wool 0.233 (\[MH08\]).
    /// - `fibre_sigma` is `γ_s` in radians: linen 0.21 (12°), silk 0.087 (5°), polyester
    ///   0.044 (2.5°) (\[S13\]). \[S13\] fits no cotton or wool: cotton takes linen's 12° (both
    ///   spun cellulose staple), wool \[S13\]'s broadest spun lobe, 30° (0.52), for its scaly,
    ///   crimped fibres.
    /// - `twist_angle_deg` is \[IM12\]'s `|ψ|`: cotton and wool 30°, silk and polyester 0°;
    ///   linen 25°, \[S13\]'s tangent offset (no twist is published for it). `twist`: cotton Z,
    ///   wool S, following \[IM12\]'s opposite signs (that their negative is Z is our reading).
    /// - `flatness`, `tau`, `density` and `specular_tint` keep their defaults: none of these
    ///   sources fits them.
    pub fn preset(name: &str) -> Option<Yarn> {
        let base = Yarn::default();
        Some(match name.trim().to_ascii_lowercase().as_str() {
            "cotton" => Yarn {
                specular: 0.175,
                fibre_sigma: 0.21,
                twist_angle_deg: 30.0,
                twist: Twist::Z,
                ..base
            },
            "linen" => Yarn {
                specular: 0.175,
                fibre_sigma: 0.21,
                twist_angle_deg: 25.0,
                twist: Twist::Z,
                ..base
            },
            "silk" => Yarn {
                specular: 0.109,
                fibre_sigma: 0.087,
                twist_angle_deg: 0.0,
                ..base
            },
            "wool" => Yarn {
                specular: 0.233,
                fibre_sigma: 0.52,
                twist_angle_deg: 30.0,
                twist: Twist::S,
                ..base
            },
            "polyester" => Yarn {
                specular: 0.226,
                fibre_sigma: 0.044,
                twist_angle_deg: 0.0,
                ..base
            },
            _ => return None,
        })
    }

    /// Set one yarn parameter; `Ok(false)` when `name` is not a yarn parameter.
    pub fn set(&mut self, name: &str, value: &str) -> Result<bool, ParamError> {
        let v = value.trim();
        let number = || parse_number(name, value);
        match name {
            "specular" => self.specular = number()?,
            "specular_tint" => self.specular_tint = number()?,
            "twist_angle_deg" => self.twist_angle_deg = number()?,
            "twist" => {
                self.twist = match v {
                    "S" | "s" => Twist::S,
                    "Z" | "z" => Twist::Z,
                    _ => {
                        return Err(ParamError::BadValue {
                            name: name.to_string(),
                            value: value.to_string(),
                            expected: "S or Z",
                        });
                    }
                }
            }
            "fibre_sigma" => self.fibre_sigma = number()?,
            "flatness" => self.flatness = number()?,
            "tau" => self.tau = number()?,
            "density" => self.density = number()?,
            _ => return Ok(false),
        }
        Ok(true)
    }

    /// Check every yarn parameter's range; `prefix` names the yarn in the error.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let check = |name: &str, value, lo, hi, range| {
            in_range(&format!("{prefix}{name}"), value, lo, hi, range)
        };
        check("specular", self.specular, 0.0, 1.0, "[0, 1]")?;
        check("specular_tint", self.specular_tint, 0.0, 1.0, "[0, 1]")?;
        check(
            "twist_angle_deg",
            self.twist_angle_deg,
            0.0,
            60.0,
            "[0, 60] degrees",
        )?;
        check(
            "fibre_sigma",
            self.fibre_sigma,
            0.02,
            1.5,
            "[0.02, 1.5] radians",
        )?;
        check("flatness", self.flatness, 0.0, 1.0, "[0, 1]")?;
        check("tau", self.tau, 0.0, 100.0, "[0, 100]")?;
        check("density", self.density, 0.0, 100.0, "[0, 100]")?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table says what the code does: every parameter is in it once, its default is
    /// the default, and its range is what `validate` accepts.
    #[test]
    fn the_parameter_table_matches_the_code() {
        let rows = parameter_rows();
        let named: Vec<&str> = ClothParams::NAMES
            .iter()
            .copied()
            .filter(|n| !["yarn", "warp", "weft"].contains(n))
            .collect();
        let mut listed: Vec<&str> = rows.iter().map(|r| r.name).collect();
        listed.sort_unstable();
        let mut want = named.clone();
        want.sort_unstable();
        assert_eq!(listed, want);
        for row in &rows {
            let mut p = ClothParams::default();
            p.set(row.name, row.default)
                .unwrap_or_else(|e| panic!("{}: {e}", row.name));
            assert_eq!(
                p,
                ClothParams::default(),
                "{}: default {}",
                row.name,
                row.default
            );
            let bounds: Vec<f32> = row
                .range
                .split(" to ")
                .map(|x| x.split(' ').next().unwrap_or("").replace('−', "-"))
                .filter_map(|x| x.parse().ok())
                .collect();
            let [lo, hi] = bounds[..] else {
                continue; // S or Z, a whole number, a range from another parameter
            };
            let takes = |v: f32| {
                // With room above `near_cells`, whose top is `far_cells`.
                let mut p = ClothParams {
                    far_cells: 1000.0,
                    ..ClothParams::default()
                };
                p.set(row.name, &v.to_string()).is_ok() && p.validate().is_ok()
            };
            assert!(
                takes(lo) && takes(hi),
                "{}: {lo} and {hi} are in range",
                row.name
            );
            let step = 1e-3 * (hi - lo).max(1.0);
            assert!(
                !takes(lo - step) && !takes(hi + step),
                "{}: beyond {}",
                row.name,
                row.range
            );
        }
    }

    #[test]
    fn every_named_parameter_can_be_set() {
        for name in ClothParams::NAMES {
            let mut p = ClothParams::default();
            let value = match name {
                "twist" => "S",
                "seed" => "7",
                "far_cells" => "3",
                "yarn" | "warp" | "weft" => "silk",
                _ => "0.375",
            };
            p.set(name, value).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_ne!(p, ClothParams::default(), "{name} changed nothing");
        }
        let mut p = ClothParams::default();
        assert!(matches!(
            p.set("glossiness", "1"),
            Err(ParamError::Unknown { .. })
        ));
        assert!(matches!(
            p.set("tau", "thick"),
            Err(ParamError::BadValue { .. })
        ));
        p.set("tau", "-1").unwrap();
        assert!(matches!(
            p.validate(),
            Err(ParamError::OutOfRange { name, .. }) if name == "warp.tau"
        ));
    }

    #[test]
    fn each_yarn_takes_its_own_parameters_and_presets() {
        let mut p = ClothParams::default();
        p.set("warp", "silk").unwrap();
        p.set("weft.tau", "2.5").unwrap();
        assert_eq!(p.warp, Yarn::preset("silk").unwrap());
        assert_eq!(p.weft.tau, 2.5);
        assert_eq!(p.weft.specular, Yarn::default().specular);
        p.set("specular", "0.3").unwrap();
        assert_eq!((p.warp.specular, p.weft.specular), (0.3, 0.3));
        assert!(matches!(
            p.set("warp", "velvet"),
            Err(ParamError::BadValue { .. })
        ));
        assert!(matches!(
            p.set("warp.seed", "1"),
            Err(ParamError::Unknown { .. })
        ));
        for name in Yarn::PRESETS {
            let y = Yarn::preset(name).unwrap();
            y.validate("").unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_ne!(y, Yarn::default(), "{name}");
        }
        // The presets differ where the sources say they do: silk's lobe is narrower than
        // cotton's, wool's broadest; filaments are untwisted.
        let get = |n| Yarn::preset(n).unwrap();
        assert!(get("polyester").fibre_sigma < get("silk").fibre_sigma);
        assert!(get("silk").fibre_sigma < get("cotton").fibre_sigma);
        assert!(get("cotton").fibre_sigma < get("wool").fibre_sigma);
        assert_eq!(get("silk").twist_angle_deg, 0.0);
    }
}
