//! The cloth model for a GPU shader: every table and constant the distant and close-up
//! models read, laid out flat as a shader reads them, and the close-up geometry sampled on a
//! grid. `web/cloth.glsl` evaluates the same formulas on these (the web viewer's 3-D view), and
//! the browser test holds the two to each other within 2 %.
//!
//! ## The choice, and why
//!
//! The shader evaluates the models themselves, term for term: the maps' trilinear and
//! anisotropic lookup and the distant model's eight class lobes and bodies (`distant.rs`); the
//! maps' point query, the yarn's shape at the point (`yarn::YarnShape::point`), and the
//! close-up model's tilted Cook–Torrance lobe, coupling, shot colour and transmission
//! (`closeup.rs`); the stray fibres and the blend. So its close-up model is the crate's at every
//! point, not at the points of a baked grid, and what it reads is small: the threads, the
//! drawdown's bits and the tables, where a grid of close-up points fine enough to zoom to a
//! few threads would take hundreds of megabytes. What the shader does not port is what is built
//! once per material: the tables, exported here.

//! ## Layouts
//!
//! Every array is `f32`, channels innermost.
//! - **Class tables**, per side (front first): `class_d` has `d_nodes²` nodes of 32 channels,
//!   `[D̄ × 8, n̄x × 8, n̄y × 8, n̄z × 8]` with the classes `[warp, weft] × [rise, flat, dive,
//!   dip]`; `class_dir` has `dir_nodes²` nodes of 16, `[Ē × 8, r × 8]`; both row by row over the
//!   equal-area map `[−1, 1]²` (`v` rows of `u`). `class_consts` has 40 per side: `1/(1 − Ē)`
//!   × 8, then `mean(X_j)` for `j` = 0..4, × 8 each. `flat_weft_d` is the flat weft's
//!   half-vector table in each side's frame, `[D̄, Σ D n]`, its normal sums not normalised
//!   (the close-up model's hidden warp reads it so; the side tables hold them normalised).
//! - **Facets**, per yarn (warp first): `facet_d`, `D` at 1025 even steps of `|h·axis|` over
//!   `[0, 1]`; `facet_albedo`, `[e1, e5]` over `albedo_grid` = (`cos θ`, azimuth sine) nodes.
//! - **Constants**: [`CONSTANT_NAMES`], in that order.
//! - **Maps** ([`GpuMaps`]): each level's column and row starts, mm, and its texels of
//!   [`TEXEL_FLOATS`] per side: `classes[warp]`, `classes[weft]`, `(warp_color, warp)`,
//!   `(weft_color, weft)`, `(cross_color, warp_cross)`, `(hider_color, weft_cross)`,
//!   `(gap, 0, 0, 0)`.
//! - **Threads** ([`GpuThreads`]): each end's and pick's `(centre mm, half thickness mm, 0, 0,
//!   colour, 0)`, and the drawdown, a byte per cell (255 where the end is up), row by row.
//! - **Yarn shape**: `shape`, sixteen numbers (see `yarn::YarnShape::gpu_constants`).
//! - **Stray fibres** ([`FibreLayer`]): the periodic mask, one byte per cell (0 or 255), which a
//!   shader filters bilinearly as the crate does.

use drawloom_weave::{Segment, Side, WeaveMaps};
use glam::Vec3;

use crate::ClothMaterial;
use crate::distant::from_table;
use crate::yarn::{CLASSES, DIR_CHANNELS, GROUPS, rotated_node};

/// Floats per texel of [`GpuLevel::texels`]: seven RGBA.
pub const TEXEL_FLOATS: usize = 28;

/// Floats per thread of [`GpuThreads`]: two RGBA.
pub const THREAD_FLOATS: usize = 8;

/// The names of [`GpuTables::constants`], in order (four to a shader `vec4`).
pub const CONSTANT_NAMES: [&str; 28] = [
    "warp_depth",
    "fibre_kr",
    "hg_norm",
    "depth_cells",
    "slant_ln_t",
    "slant_inv_mean",
    "slant_inv_rest",
    "cell_mm",
    "hg_g1",
    "hg_g2",
    "hg_w",
    "probe_step_mm",
    "fibre_cover_front",
    "fibre_cover_back",
    "near_cells",
    "far_cells",
    "warp_specular",
    "warp_specular_tint",
    "weft_specular",
    "weft_specular_tint",
    "warp_mean_cos",
    "weft_mean_cos",
    "fibre_period_mm",
    "depth_mm",
    "repeat_width_mm",
    "repeat_height_mm",
    "levels",
    "unused",
];

/// The stray fibres' periodic mask.
#[derive(Clone, Debug)]
pub struct FibreLayer {
    /// Cells across (and down) one period.
    pub res: usize,
    /// The period, mm.
    pub period_mm: f32,
    /// `[front, back]`, `res²` bytes each, row by row.
    pub cells: [Vec<u8>; 2],
}

/// Every table and constant of a material, for a shader (see the module documentation).
#[derive(Clone, Debug)]
pub struct GpuTables {
    /// Nodes per side of the half-vector tables.
    pub d_nodes: usize,
    /// `[side][node][32]`.
    pub class_d: Vec<f32>,
    /// Nodes per side of the direction tables.
    pub dir_nodes: usize,
    /// `[side][node][16]`.
    pub class_dir: Vec<f32>,
    /// `[side][40]`.
    pub class_consts: Vec<f32>,
    /// `[side][node][4]`: the flat weft's half-vector table as the close-up model's hidden
    /// warp reads it, `[D̄, Σ D n]` (the sum not normalised), on `d_nodes²` nodes.
    pub flat_weft_d: Vec<f32>,
    /// `[yarn][1025]`.
    pub facet_d: Vec<f32>,
    /// `[yarn][cos][sine][2]`.
    pub facet_albedo: Vec<f32>,
    /// `(cos θ, azimuth sine)` nodes of `facet_albedo`.
    pub albedo_grid: [usize; 2],
    /// [`CONSTANT_NAMES`].
    pub constants: Vec<f32>,
    /// The stray fibres, when there are any.
    pub fibres: Option<FibreLayer>,
    /// The yarn's shape.
    pub shape: [f32; 16],
}

/// The threads and the drawdown, for the point query.
#[derive(Clone, Debug)]
pub struct GpuThreads {
    /// [`THREAD_FLOATS`] per end.
    pub warp: Vec<f32>,
    /// [`THREAD_FLOATS`] per pick.
    pub weft: Vec<f32>,
    /// `ends × picks` bytes, row by row (pick 1 first): 255 where the end is up.
    pub up: Vec<u8>,
}

/// One level of the maps.
#[derive(Clone, Debug)]
pub struct GpuLevel {
    /// Texels across and down.
    pub width: usize,
    /// Texels down.
    pub height: usize,
    /// Where each column starts, mm (`width + 1`).
    pub col_start: Vec<f32>,
    /// Where each row starts, mm (`height + 1`).
    pub row_start: Vec<f32>,
    /// `[front, back]`, [`TEXEL_FLOATS`] per texel, row by row.
    pub texels: [Vec<f32>; 2],
}

/// The maps' whole pyramid, finest first.
#[derive(Clone, Debug)]
pub struct GpuMaps {
    /// The levels; the last is one texel.
    pub levels: Vec<GpuLevel>,
}

impl GpuMaps {
    /// The pyramid of `maps`.
    pub fn new(maps: &WeaveMaps) -> GpuMaps {
        let levels = maps
            .levels()
            .iter()
            .map(|l| {
                let pack = |side: Side| {
                    let mut out = Vec::with_capacity(l.width * l.height * TEXEL_FLOATS);
                    for r in 0..l.height {
                        for c in 0..l.width {
                            let t = l.texel(side, c, r);
                            out.extend_from_slice(&t.classes[0]);
                            out.extend_from_slice(&t.classes[1]);
                            for (rgb, a) in [
                                (t.warp_color, t.warp),
                                (t.weft_color, t.weft),
                                (t.cross_color, t.warp_cross),
                                (t.hider_color, t.weft_cross),
                            ] {
                                out.extend_from_slice(&rgb);
                                out.push(a);
                            }
                            out.extend_from_slice(&[t.gap, 0.0, 0.0, 0.0]);
                        }
                    }
                    out
                };
                GpuLevel {
                    width: l.width,
                    height: l.height,
                    col_start: l.col_start().to_vec(),
                    row_start: l.row_start().to_vec(),
                    texels: [pack(Side::Front), pack(Side::Back)],
                }
            })
            .collect();
        GpuMaps { levels }
    }
}

impl ClothMaterial {
    /// The tables and constants a shader needs (see [`crate::gpu`]).
    pub fn gpu_tables(&self) -> GpuTables {
        let (mut class_d, mut class_dir, mut class_consts) = (Vec::new(), Vec::new(), Vec::new());
        let (mut d_nodes, mut dir_nodes) = (0, 0);
        for t in &self.tables.sides {
            let (g, nodes) = t.d.nodes();
            d_nodes = g;
            nodes.iter().for_each(|n| class_d.extend_from_slice(n));
            let (g, nodes) = t.dir.nodes();
            dir_nodes = g;
            nodes.iter().for_each(|n| class_dir.extend_from_slice(n));
            class_consts.extend_from_slice(&t.inv_rest);
            for j in 0..4 {
                let mut sum = [0.0f32; CLASSES];
                for g in 0..GROUPS {
                    for (s, v) in sum.iter_mut().zip(&t.x_mean[j][g]) {
                        *s += v;
                    }
                }
                class_consts.extend_from_slice(&sum);
            }
        }
        // The flat weft's own table, turned into each side's frame (as `SideTables` turns
        // every class's), its normal sums kept as they are: what `FlatWeft::reflect` reads.
        let flat = &self.tables.classes[1][Segment::Flat as usize];
        let (g, nodes) = flat.d.nodes();
        let mut flat_weft_d = Vec::with_capacity(2 * g * g * 4);
        for side in [Side::Front, Side::Back] {
            for j in 0..g {
                for i in 0..g {
                    let v = nodes[rotated_node(side, 1, g, i, j)];
                    let n = from_table(side, 1, Vec3::new(v[1], v[2], v[3]));
                    flat_weft_d.extend_from_slice(&[v[0], n.x, n.y, n.z]);
                }
            }
        }
        let (mut facet_d, mut facet_albedo) = (Vec::new(), Vec::new());
        let mut albedo_grid = [0; 2];
        for pop in &self.fibre_pops {
            let (d, ct, grid) = pop.tables();
            facet_d.extend_from_slice(d);
            ct.iter().for_each(|e| facet_albedo.extend_from_slice(e));
            albedo_grid = grid;
        }
        let p = &self.params;
        let fibres = self
            .fibre_layer()
            .map(|(res, period_mm, cells)| FibreLayer {
                res,
                period_mm,
                cells,
            });
        let constants = vec![
            self.warp_depth,
            p.fibre_kr,
            self.hg_norm,
            self.depth_mm / self.maps.cell_mm(),
            self.slant.ln_t,
            self.slant.inv_mean,
            self.slant.inv_rest,
            self.maps.cell_mm(),
            self.hg.g1,
            self.hg.g2,
            self.hg.w,
            self.probe_step_mm,
            self.fibre_cover[0],
            self.fibre_cover[1],
            p.near_cells,
            p.far_cells,
            p.warp.specular,
            p.warp.specular_tint,
            p.weft.specular,
            p.weft.specular_tint,
            self.fibre_pops[0].mean_cos,
            self.fibre_pops[1].mean_cos,
            fibres.as_ref().map_or(1.0, |f| f.period_mm),
            self.depth_mm,
            self.maps.width_mm(),
            self.maps.height_mm(),
            self.maps.levels().len() as f32,
            0.0,
        ];
        debug_assert_eq!(constants.len(), CONSTANT_NAMES.len());
        debug_assert_eq!(DIR_CHANNELS * CLASSES, 16);
        GpuTables {
            d_nodes,
            class_d,
            dir_nodes,
            class_dir,
            class_consts,
            flat_weft_d,
            facet_d,
            facet_albedo,
            albedo_grid,
            constants,
            fibres,
            shape: self.shape.gpu_constants(),
        }
    }

    /// The threads and the drawdown (see [`crate::gpu`]).
    pub fn gpu_threads(&self) -> GpuThreads {
        let thread = |t: &drawloom_weave::Thread| {
            let c = t.color;
            [
                t.center_mm(),
                0.5 * t.thickness_mm,
                0.0,
                0.0,
                c[0],
                c[1],
                c[2],
                0.0,
            ]
        };
        let w = &self.weave;
        let mut up = Vec::with_capacity(w.ends() * w.picks());
        for j in 0..w.picks() {
            for i in 0..w.ends() {
                up.push(if w.warp_up(i, j) { 255 } else { 0 });
            }
        }
        GpuThreads {
            warp: w.warp.iter().flat_map(thread).collect(),
            weft: w.weft.iter().flat_map(thread).collect(),
            up,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ClothParams;
    use drawloom_weave::Weave;
    use drawloom_wif::Rgb8;

    /// A red-and-blue 2/2 twill with gaps.
    fn twill() -> ClothMaterial {
        let rows: Vec<Vec<bool>> = ["##..", ".##.", "..##", "#..#"]
            .iter()
            .map(|r| r.chars().map(|c| c == '#').collect())
            .collect();
        let weave = Weave::from_drawdown(&rows, Rgb8([200, 40, 30]), Rgb8([30, 40, 200]), 0.5, 0.8);
        ClothMaterial::new(&weave, ClothParams::default()).expect("defaults are valid")
    }

    #[test]
    fn the_export_has_the_sizes_its_layout_says() {
        let m = twill();
        let t = m.gpu_tables();
        assert_eq!(t.class_d.len(), 2 * t.d_nodes * t.d_nodes * 32);
        assert_eq!(t.class_dir.len(), 2 * t.dir_nodes * t.dir_nodes * 16);
        assert_eq!(t.class_consts.len(), 80);
        assert_eq!(t.flat_weft_d.len(), 2 * t.d_nodes * t.d_nodes * 4);
        assert_eq!(t.facet_d.len(), 2 * 1025);
        assert_eq!(
            t.facet_albedo.len(),
            2 * 2 * t.albedo_grid[0] * t.albedo_grid[1]
        );
        assert_eq!(t.constants.len(), CONSTANT_NAMES.len());
        let maps = GpuMaps::new(m.maps());
        assert_eq!(maps.levels.len(), m.maps().levels().len());
        for l in &maps.levels {
            assert_eq!(l.texels[1].len(), l.width * l.height * TEXEL_FLOATS);
            assert_eq!(l.col_start.len(), l.width + 1);
        }
        let threads = m.gpu_threads();
        assert_eq!(threads.warp.len(), m.weave().ends() * THREAD_FLOATS);
        assert_eq!(threads.up.len(), m.weave().ends() * m.weave().picks());
    }

    #[test]
    fn the_maps_level_0_is_the_lookup_at_a_cell_centre() {
        let m = twill();
        let maps = GpuMaps::new(m.maps());
        let t = m.maps().lookup(
            Side::Front,
            0.5 * m.maps().cell_mm(),
            0.5 * m.maps().cell_mm(),
            0.0,
        );
        let l0 = &maps.levels[0].texels[0];
        assert!((l0[8 + 3] - t.warp).abs() < 1e-5);
    }
}
