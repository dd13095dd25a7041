//! `drawloom`: woven cloth from weaving drafts.
//!
//! - `drawloom info FILE [--json]`: what the draft is, its colours, density, floats, warnings.
//! - `drawloom draft [FILE] [-o draft.png|draft.svg] [--back] [--cell N] [layout]`: the draft
//!   as weaving programs draw it, numbered, with its repeats; with no FILE, the built-in
//!   example draft.
//! - `drawloom render [FILE.wif]`: the demo scene (a draped cloth) with the built-in draft or
//!   the one given, path traced.
//! - `drawloom bsdf eval|plot [FILE]`: the cloth BSDF for material work and debugging.
//! - `drawloom maps [FILE] -o DIR`: the weave maps (colour front and back, grammar, gaps) at
//!   every mip level, and a contact sheet of them all.

mod bsdf_tool;
mod demo;
mod export;
mod fabric;
mod flags;
mod gallery;
mod info;
mod maps_image;
mod output;
mod serve;
mod thresholds;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use drawloom_weave::{Side, Weave, WeaveOptions};
use drawloom_wif::{Limits, ReadDraft};
use output::ImageFile;

/// The built-in example draft: an 8-shaft snowflake twill in four colours, written for
/// drawloom.
pub const EXAMPLE_WIF: &str = include_str!("drafts/snowflake.wif");

#[derive(Parser)]
#[command(
    name = "drawloom",
    version,
    about = "Woven cloth from weaving drafts (WIF)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Describe a draft: size, loom, colours, density, longest floats and the reader's warnings.
    #[command(after_help = "Examples:\n  \
        drawloom info towel.wif\n  \
        drawloom info --json towel.wif          # the drawdown, threading, tie-up, sett, floats\n  \
        drawloom info towel.wif --epi 24 --ppi 20   # the sett it would be woven at")]
    Info {
        /// The WIF file.
        file: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        sett: SettArgs,
    },
    /// Draw the draft: threading, tie-up, treadling or lift plan, colours and drawdown.
    #[command(after_help = "Examples:\n  \
        drawloom draft                          # the built-in draft, to drawloom-draft.png\n  \
        drawloom draft towel.wif                # to towel-draft.png\n  \
        drawloom draft towel.wif --back --cell 8 -o back.png\n  \
        drawloom draft towel.wif -o towel.svg   # vector, with real text\n  \
        drawloom draft towel.wif --threading bottom --end-1 right   # Scandinavian layout")]
    Draft(DraftArgs),
    /// Render the demo scene (a draped cloth) with the built-in draft, FILE.wif's draft on the
    /// demo scene, or a SCENE.toml.
    #[command(after_help = "Examples:\n  \
        drawloom render                         # the demo, to drawloom-demo.png\n  \
        drawloom render towel.wif               # the draft on the demo drape, to towel.png\n  \
        drawloom render towel.wif --epi 24 --ppi 20 --param yarn=linen\n  \
        drawloom render scene.toml --time 60 --denoise -o scene.exr\n  \
        drawloom render scene.toml --spp 256 --aov albedo,normal --stats")]
    Render(RenderArgs),
    /// The cloth flat, seen from above at true scale under soft light, front or back, with
    /// rulers in cm and inches: what a weaver checks before weaving.
    #[command(after_help = "Examples:\n  \
        drawloom fabric towel.wif               # 10 cm across, to towel-fabric.png\n  \
        drawloom fabric towel.wif --back --size 4in\n  \
        drawloom fabric towel.wif --size 20x10cm --width 1200 --height 600 --epi 24")]
    Fabric(FabricArgs),
    /// Bake the cloth into a PBR texture set that tiles, with a glTF 2.0 material (sheen,
    /// anisotropy, alpha, optionally transmission), a U3M material and a Blender script.
    #[command(after_help = "Examples:\n  \
        drawloom bake towel.wif                 # to towel-bake/: maps, towel.gltf, towel.u3m\n  \
        drawloom bake towel.wif -o out --repeats 2 --size 2048 --depth 16 --exr\n  \
        drawloom bake towel.wif --glb --mesh shirt.obj --mm-per-uv 500\n  \
        drawloom bake towel.wif --light 45 --transmission --epi 24 --ppi 20")]
    Bake(BakeArgs),
    /// Serve the web viewer on localhost (build it first with `bash web/build.sh`), with
    /// FILE.wif opened in it.
    #[command(after_help = "Examples:\n  \
        drawloom serve                          # the built-in draft, on a free port\n  \
        drawloom serve towel.wif --port 8080")]
    Serve {
        /// A WIF draft for the page to open first.
        file: Option<PathBuf>,
        /// The port on 127.0.0.1 (a free one when left out).
        #[arg(long, default_value_t = 0)]
        port: u16,
        /// The viewer's folder (the repository's `web/` when left out).
        #[arg(long)]
        root: Option<PathBuf>,
    },
    /// The cloth BSDF of a draft, for material work and debugging.
    Bsdf {
        #[command(subcommand)]
        action: BsdfAction,
    },
    /// Render and measure the paper's capabilities from the scenes in `scenes/`, and write
    /// the gallery page and its images.
    Gallery {
        /// Only these capabilities (repeatable): lod, front-back, colours, self-design, shot,
        /// gaps, garment.
        #[arg(long)]
        only: Vec<String>,
        /// Small images and few samples: what the tests run.
        #[arg(long)]
        quick: bool,
        /// The folder of scenes.
        #[arg(long, default_value = "scenes")]
        scenes: PathBuf,
        /// Where the images go.
        #[arg(short, long, default_value = "docs/gallery")]
        output: PathBuf,
        /// The page to write (none with `--quick` unless given).
        #[arg(long)]
        doc: Option<PathBuf>,
        /// Print each capability's report as one line of JSON.
        #[arg(long)]
        json: bool,
        /// Worker threads, 1 to 1024 (all cores when left out).
        #[arg(long, value_parser = flags::threads)]
        threads: Option<usize>,
    },
    /// Write the weave maps (front and back colour, grammar, gaps) for every mip level, and a
    /// contact sheet of them all.
    #[command(after_help = "Examples:\n  \
        drawloom maps towel.wif                 # to towel-maps/\n  \
        drawloom maps -o maps                   # the built-in draft's")]
    Maps {
        /// The WIF file; the built-in example draft when left out.
        file: Option<PathBuf>,
        /// Output folder (FILE's name with `-maps` here, or `drawloom-maps` for the built-in
        /// draft).
        #[arg(short, long)]
        output: Option<PathBuf>,
        #[command(flatten)]
        sett: SettArgs,
    },
    /// List every cloth parameter (`--param NAME=VALUE`, a scene's `params`): its default,
    /// the values it takes, what it does and where the paper has it.
    Params {
        /// Print one JSON array instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Compare a render with a reference, both EXR of one size: the RMS error over every
    /// pixel and channel, and as a share of the reference's mean.
    #[command(after_help = "Example:\n  \
        drawloom render scene.toml --spp 4096 -o ref.exr\n  \
        drawloom render scene.toml --time 10 -o quick.exr\n  \
        drawloom diff quick.exr ref.exr")]
    Diff {
        /// The render.
        image: PathBuf,
        /// The reference.
        reference: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// What `render` takes.
#[derive(clap::Args)]
struct RenderArgs {
    /// A WIF draft to put on the demo scene, or a TOML scene; the demo when left out.
    file: Option<PathBuf>,
    /// Output image: `.png` (8-bit sRGB) or `.exr` (float, linear). FILE's name with `.png`
    /// here when left out (`towel.wif` writes `towel.png`), or `drawloom-demo.png` for the
    /// demo.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Image width, 1 to 16384 (the scene's, else 720).
    #[arg(long, value_parser = flags::image_side)]
    width: Option<usize>,
    /// Image height, 1 to 16384 (the scene's, else 576).
    #[arg(long, value_parser = flags::image_side)]
    height: Option<usize>,
    /// Samples per pixel, 1 to 65536 (the scene's, else 16).
    #[arg(long, value_parser = flags::spp)]
    spp: Option<usize>,
    /// Longest path in segments, 1 to 64, as Mitsuba's max_depth (the scene's, else 3).
    #[arg(long, value_parser = flags::depth)]
    depth: Option<usize>,
    /// Seed (the scene's, else 0).
    #[arg(long, value_parser = flags::seed)]
    seed: Option<u64>,
    /// Exposure in stops, -64 to 64: scales the image, PNG or EXR (not the AOVs' data).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = flags::exposure)]
    exposure: f32,
    /// Worker threads, 1 to 1024 (all cores when left out).
    #[arg(long, value_parser = flags::threads)]
    threads: Option<usize>,
    /// Print the render time, samples per second and BVH build time.
    #[arg(long)]
    stats: bool,
    /// `path` (the full path tracer) or `direct` (direct light and transmission only, the
    /// paper's ray tracer; the same as `--depth 2`).
    #[arg(long, value_enum, default_value = "path")]
    mode: ModeArg,
    /// Pixel filter (the scene's, else box); `gaussian` has a standard deviation of 0.5 px.
    #[arg(long, value_enum)]
    filter: Option<FilterArg>,
    /// Level of detail from ray footprints (the scene's, else on); `off` shades every hit
    /// as one point of one thread, which aliases from afar.
    #[arg(long, value_enum)]
    lod: Option<OnOff>,
    /// Extra images beside the output: any of `albedo`, `normal`, `level`, comma-separated.
    #[arg(long, value_delimiter = ',')]
    aov: Vec<AovArg>,
    /// Write the AOVs as layers of the one EXR output (`albedo.R`, …) instead of files beside
    /// it.
    #[arg(long = "aov-layers")]
    aov_layers: bool,
    /// A cloth parameter, `NAME=VALUE` (repeatable).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
    /// Render in passes until SECONDS (0.01 to 10⁶) are spent, and write the mean of every
    /// pass: the image at that point. Each pass doubles the samples; one that cannot double
    /// them all in the time left doubles the noisiest pixels'. `--spp`, when given, caps the
    /// samples a pixel.
    #[arg(long, value_name = "SECONDS", value_parser = flags::render_time)]
    time: Option<f32>,
    /// Denoise, guided by the albedo and normal of what each pixel's samples meet first;
    /// the weave's pattern is kept (the filter works on the light divided by the albedo).
    #[arg(long)]
    denoise: bool,
    /// Tone mapping of PNG output: `filmic` rolls highlights off, `aces` is Narkowicz's
    /// ACES fit, `clamp` clips at 1. EXR output stays linear.
    #[arg(long, value_enum, default_value = "filmic")]
    tonemap: TonemapArg,
    #[command(flatten)]
    sett: SettArgs,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum TonemapArg {
    Filmic,
    Aces,
    Clamp,
}

impl TonemapArg {
    fn curve(self) -> drawloom_render::Tonemap {
        match self {
            TonemapArg::Filmic => drawloom_render::Tonemap::Filmic,
            TonemapArg::Aces => drawloom_render::Tonemap::Aces,
            TonemapArg::Clamp => drawloom_render::Tonemap::Clamp,
        }
    }
}

/// What both `bsdf` actions take: the draft and the material.
#[derive(clap::Args)]
struct MaterialArgs {
    /// The WIF file; the built-in example draft when left out.
    file: Option<PathBuf>,
    /// A cloth parameter, `NAME=VALUE` (repeatable); see `drawloom-cloth`'s parameter table.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
}

/// The sett, over the draft's own: what every command that reads a draft takes.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
struct SettArgs {
    /// Ends per inch, 1 to 500 (the draft's, where plausible, else 20).
    #[arg(long, value_parser = flags::sett, conflicts_with = "ends_per_cm")]
    epi: Option<f64>,
    /// Picks per inch, 1 to 500 (the draft's, where plausible, else 20).
    #[arg(long, value_parser = flags::sett, conflicts_with = "picks_per_cm")]
    ppi: Option<f64>,
    /// Ends per centimetre, 0.4 to 200.
    #[arg(long, value_parser = flags::sett_cm)]
    ends_per_cm: Option<f64>,
    /// Picks per centimetre, 0.4 to 200.
    #[arg(long, value_parser = flags::sett_cm)]
    picks_per_cm: Option<f64>,
    /// Thread thickness, a fraction of the spacing, 0.05 to 1 (the draft's).
    #[arg(long, value_parser = flags::thickness)]
    thickness: Option<f64>,
}

impl SettArgs {
    fn overrides(&self) -> drawloom_weave::SettOverrides {
        drawloom_weave::SettOverrides {
            epi: self.epi.or(self.ends_per_cm.map(|c| c * 2.54)),
            ppi: self.ppi.or(self.picks_per_cm.map(|c| c * 2.54)),
            thickness: self.thickness,
        }
    }
}

/// The weave options of a draft at the sett asked for, the draft's own, or (where that is
/// implausible) the fallback, saying so.
/// `drawloom bake`'s arguments.
#[derive(clap::Args)]
struct BakeArgs {
    /// The WIF file; the built-in example draft when left out.
    file: Option<PathBuf>,
    /// Output folder (FILE's name with `-bake` here, or `drawloom-bake`).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Repeats the texture covers: `N` each way, or `NxM` across and down (1 to 64).
    #[arg(long, default_value = "1", value_parser = flags::repeats)]
    repeats: [u32; 2],
    /// Pixels along the texture's longer side, 16 to 8192 (the other side keeps the repeat's
    /// proportions).
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u16).range(16..=8192))]
    size: u16,
    /// Bits per PNG channel: 8 or 16.
    #[arg(long, default_value_t = 8, value_parser = flags::png_depth)]
    depth: u8,
    /// Also write the colour, normal, roughness and sheen maps as float EXR.
    #[arg(long)]
    exr: bool,
    /// One binary `.glb` with the images inside, instead of `.gltf` with files beside it.
    #[arg(long)]
    glb: bool,
    /// Also write the light through the threads, as KHR_materials_transmission.
    #[arg(long)]
    transmission: bool,
    /// The light the base colour is the albedo under: `sky` (uniform), or a lamp's angle from
    /// the normal in degrees (0 to 89).
    #[arg(long, default_value = "sky", value_parser = flags::bake_light)]
    light: drawloom_cloth::bake::BakeLight,
    /// A mesh (`.obj`, `.gltf`, `.glb`) to carry the material instead of the plane.
    #[arg(long)]
    mesh: Option<PathBuf>,
    /// Millimetres of cloth a unit of the mesh's UVs spans (with --mesh).
    #[arg(long = "mm-per-uv", default_value_t = 1000.0, allow_negative_numbers = true, value_parser = flags::mm_per_uv)]
    mm_per_uv: f32,
    /// A cloth parameter, `NAME=VALUE` (repeatable).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
    #[command(flatten)]
    sett: SettArgs,
}

/// `drawloom fabric`'s arguments.
#[derive(clap::Args)]
struct FabricArgs {
    /// The WIF file; the built-in example draft when left out.
    file: Option<PathBuf>,
    /// Output PNG (FILE's name with `-fabric.png` here, or `drawloom-fabric.png`).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Show the back, as the weaver sees it after turning the cloth over left to right.
    #[arg(long)]
    back: bool,
    /// The area shown: `10cm`, `80mm`, `4in`, or both sides as `12x8cm` (5 mm to 2 m a side;
    /// the height from the picture's aspect when one side is given).
    #[arg(long, default_value = "10cm")]
    size: fabric::Area,
    /// Width of the cloth's picture in pixels, 1 to 16384.
    #[arg(long, default_value_t = 800, value_parser = flags::image_side)]
    width: usize,
    /// Height of the cloth's picture in pixels, 1 to 16384.
    #[arg(long, default_value_t = 600, value_parser = flags::image_side)]
    height: usize,
    /// Samples per pixel, 1 to 65536.
    #[arg(long, default_value_t = 32, value_parser = flags::spp)]
    spp: usize,
    /// Worker threads, 1 to 1024 (all cores when left out).
    #[arg(long, value_parser = flags::threads)]
    threads: Option<usize>,
    /// A cloth parameter, `NAME=VALUE` (repeatable).
    #[arg(long = "param", value_name = "NAME=VALUE")]
    params: Vec<String>,
    #[command(flatten)]
    sett: SettArgs,
}

/// `drawloom draft`'s arguments.
#[derive(clap::Args)]
struct DraftArgs {
    /// The WIF file; the built-in example draft when left out.
    file: Option<PathBuf>,
    /// Output, `.png` or `.svg` (FILE's name with `-draft.png` here, or `drawloom-draft.png`
    /// for the built-in draft). A draft too large for one page writes `NAME-page1.png`, ….
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Draw the back of the cloth.
    #[arg(long)]
    back: bool,
    /// Pixels per cell (automatic when left out: 6 to 16, as the draft's size allows).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..=64))]
    cell: Option<u16>,
    /// Where the threading stands: `top` (pick 1 at the top) or `bottom` (pick 1 at the
    /// bottom).
    #[arg(long, value_enum, default_value = "top")]
    threading: UpDown,
    /// Where the tie-up and treadling stand.
    #[arg(long = "tie-up", value_enum, default_value = "right")]
    tie_up: LeftRight,
    /// Where end 1 stands.
    #[arg(long = "end-1", value_enum, default_value = "left")]
    end_1: LeftRight,
    /// Cell shape: `proportional` draws each thread as wide as its spacing; `auto` does so
    /// for a thick-and-thin sett.
    #[arg(long, value_enum, default_value = "auto")]
    cells: CellsArg,
    /// Number every N threads (default 10, or 4 on drafts of 40 threads or fewer).
    #[arg(long = "number-every", value_parser = clap::value_parser!(u16).range(1..=1000))]
    number_every: Option<u16>,
    #[command(flatten)]
    sett: SettArgs,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum UpDown {
    Top,
    Bottom,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum LeftRight {
    Left,
    Right,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum CellsArg {
    Auto,
    Square,
    Proportional,
}

fn sett_of(draft: &drawloom_wif::Draft, sett: &SettArgs) -> WeaveOptions {
    let s = drawloom_weave::sett(draft, &sett.overrides());
    for w in &s.warnings {
        output::note(&format!("warning: {w}"));
    }
    s.options
}

/// The weave of a draft at [`sett_of`]'s sett.
fn weave_of(draft: &drawloom_wif::Draft, sett: &SettArgs) -> Weave {
    Weave::from_draft(draft, &sett_of(draft, sett))
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum OnOff {
    On,
    Off,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ModeArg {
    Path,
    Direct,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum FilterArg {
    Box,
    Gaussian,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum AovArg {
    Albedo,
    Normal,
    Level,
}

impl AovArg {
    fn name(self) -> &'static str {
        match self {
            AovArg::Albedo => "albedo",
            AovArg::Normal => "normal",
            AovArg::Level => "level",
        }
    }
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum SideArg {
    Front,
    Back,
}

#[derive(Subcommand)]
enum BsdfAction {
    /// Read `u v theta_i phi_i theta_o phi_o` lines (mm, radians; phi from the warp;
    /// theta > π/2 on the far side) and print `r g b pdf pass` for each.
    Eval {
        #[command(flatten)]
        material: MaterialArgs,
        /// Footprint radius in millimetres, 1e-6 to 1e6 (it picks close-up, distant or the
        /// blend).
        #[arg(long, default_value_t = 0.01, value_parser = flags::footprint)]
        footprint: f32,
        /// The face the angles refer to.
        #[arg(long, value_enum, default_value = "front")]
        side: SideArg,
        /// Read the lines from this file instead of standard input.
        #[arg(long)]
        input: Option<PathBuf>,
    },
    /// Write hemispherical images and polar slices of the lobes.
    Plot {
        #[command(flatten)]
        material: MaterialArgs,
        /// Output folder.
        #[arg(short, long, default_value = "drawloom-bsdf")]
        output: PathBuf,
        /// Angle of the light from the normal, degrees, 0 to 89.9.
        #[arg(long, default_value_t = 45.0, value_parser = flags::theta_degrees)]
        theta_i: f32,
    },
}

/// The cloth material of a draft.
fn material(args: &MaterialArgs) -> Result<drawloom_cloth::ClothMaterial> {
    let read = load_warning(args.file.as_deref())?;
    let params = bsdf_tool::params(&args.params)?;
    let weave = Weave::from_draft(&read.draft, &WeaveOptions::default());
    Ok(drawloom_cloth::ClothMaterial::new(&weave, params)?)
}

/// Read a draft from a file, or the built-in example.
fn load(file: Option<&Path>) -> Result<ReadDraft> {
    let limits = Limits::default();
    match file {
        Some(path) => Ok(drawloom_wif::read_file(path, &limits)?),
        None => drawloom_wif::read_str(EXAMPLE_WIF, &limits)
            .map_err(|e| e.with_path("<built-in example>").into()),
    }
}

/// [`load`], printing the reader's warnings to stderr.
fn load_warning(file: Option<&Path>) -> Result<ReadDraft> {
    let read = load(file)?;
    let name = file.map_or("<built-in example>".into(), |p| p.display().to_string());
    for w in &read.warnings {
        output::note(&format!("{name}: warning: {w}"));
    }
    Ok(read)
}

/// A worker pool of `threads` threads (all cores when `None`).
fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .context("starting the worker threads")
}

/// `drawloom info`.
fn info_command(file: &Path, json: bool, sett: &SettArgs) -> Result<()> {
    let read = load(Some(file))?;
    let weave = weave_of(&read.draft, sett);
    if json {
        output::stdout(&format!("{}\n", info::json(&read, &weave)?))
    } else {
        output::stdout(&info::text(&read, &weave))
    }
}

/// `drawloom draft`: one file, or one per page when the draft is cut into pages
/// (`NAME-page1.png`, …).
fn draft_command(args: DraftArgs) -> Result<()> {
    use draft_image::{Horizontal, Vertical};
    use drawloom_draw::draft as draft_image;
    let out = named_after(
        args.output.clone(),
        args.file.as_deref(),
        "drawloom-draft.png",
        "-draft.png",
    );
    let format = output::format_of(&out, &[output::Format::Png, output::Format::Svg])?;
    let read = load_warning(args.file.as_deref())?;
    let weave = weave_of(&read.draft, &args.sett);
    let title = title_of(&read, args.file.as_deref());
    let style = draft_image::DraftStyle {
        cell: args.cell.map(usize::from),
        side: Side::from_back(args.back),
        layout: draft_image::Layout {
            threading: match args.threading {
                UpDown::Top => Vertical::Top,
                UpDown::Bottom => Vertical::Bottom,
            },
            tie_up: match args.tie_up {
                LeftRight::Left => Horizontal::Left,
                LeftRight::Right => Horizontal::Right,
            },
            end_1: match args.end_1 {
                LeftRight::Left => Horizontal::Left,
                LeftRight::Right => Horizontal::Right,
            },
        },
        cells: match args.cells {
            CellsArg::Auto => draft_image::Cells::Auto,
            CellsArg::Square => draft_image::Cells::Square,
            CellsArg::Proportional => draft_image::Cells::Proportional,
        },
        number_every: args.number_every.map(usize::from),
        title,
    };
    let plan = draft_image::Plan::new(
        &read.draft,
        &weave,
        &style,
        drawloom_render::limits::DRAWING_PIXELS.value(),
    )
    .map_err(|e| {
        let cap = drawloom_render::limits::DRAWING_PIXELS
            .check(e.pixels)
            .unwrap_err();
        anyhow::Error::new(cap).context(format!("{e} (--cell)"))
    })?;
    let pages = plan.pages();
    let path_of = |k: usize| {
        if pages.len() == 1 {
            out.clone()
        } else {
            let stem = out.file_stem().unwrap_or_default().to_string_lossy();
            let ext = out.extension().unwrap_or_default().to_string_lossy();
            out.with_file_name(format!("{stem}-page{}.{ext}", k + 1))
        }
    };
    for k in 0..pages.len() {
        output::check_writable(&path_of(k))?;
    }
    for (k, page) in pages.iter().enumerate() {
        let path = path_of(k);
        match format {
            output::Format::Svg => {
                let mut svg =
                    drawloom_draw::canvas::Svg::new(page.width, page.height, draft_image::PAPER);
                plan.draw(k, &mut svg);
                output::write_atomic(&path, svg.finish().as_bytes())?;
            }
            _ => {
                let mut image = output::Image::new(page.width, page.height, draft_image::PAPER);
                plan.draw(k, &mut image);
                image.save_png(&path)?;
            }
        }
        output::note(&format!(
            "wrote {} ({}×{} px)",
            path.display(),
            page.width,
            page.height
        ));
    }
    Ok(())
}

/// What `render` was given to render.
enum RenderInput<'a> {
    /// A WIF draft on the demo scene; the built-in one when `None`.
    Draft(Option<&'a Path>),
    /// A TOML scene.
    Scene(&'a Path),
}

/// Which input `file` is, by its extension: a scene named `.txt` must not be read as a draft.
fn render_input(file: Option<&Path>) -> Result<RenderInput<'_>> {
    let Some(file) = file else {
        return Ok(RenderInput::Draft(None));
    };
    let ext = file
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("toml") => Ok(RenderInput::Scene(file)),
        Some("wif") => Ok(RenderInput::Draft(Some(file))),
        _ => anyhow::bail!("{}: expected a .wif draft or a .toml scene", file.display()),
    }
}

/// The output a command writes: the one given, else one named after its input (its file
/// name without the extension, then `suffix`, in the current folder), else `builtin`.
fn named_after(
    given: Option<PathBuf>,
    input: Option<&Path>,
    builtin: &str,
    suffix: &str,
) -> PathBuf {
    given.unwrap_or_else(|| match input.and_then(Path::file_stem) {
        Some(stem) => {
            let mut name = stem.to_os_string();
            name.push(suffix);
            PathBuf::from(name)
        }
        None => PathBuf::from(builtin),
    })
}

/// `drawloom render`.
fn render_command(args: RenderArgs) -> Result<()> {
    let output_path = named_after(
        args.output.clone(),
        args.file.as_deref(),
        "drawloom-demo.png",
        ".png",
    );
    let formats = [output::Format::Png, output::Format::Exr];
    let format = output::format_of(&output_path, &formats)?;
    let load = std::time::Instant::now();
    let (scene, camera, mut settings) = match render_input(args.file.as_deref())? {
        RenderInput::Scene(path) => {
            if !args.params.is_empty() {
                anyhow::bail!("--param is for the demo; a scene file sets its materials' params");
            }
            let loaded = drawloom_render::load_scene(path)?;
            for w in &loaded.warnings {
                output::note(w);
            }
            (loaded.scene, loaded.camera, loaded.settings)
        }
        RenderInput::Draft(path) => {
            let read = load_warning(path)?;
            let params = bsdf_tool::params(&args.params)?;
            let options = sett_of(&read.draft, &args.sett);
            let (scene, camera) = demo::scene(&read.draft, &options, params, 1.0)?;
            (scene, camera, drawloom_render::Settings::default())
        }
    };
    let load_s = load.elapsed().as_secs_f64();
    apply_overrides(&args, &mut settings)?;
    let (width, height) = (settings.width, settings.height);
    drawloom_render::limits::IMAGE_PIXELS
        .check((width * height) as u64)
        .with_context(|| {
            format!(
                "an image of {width} × {height} (from --width/--height or the scene) is too large"
            )
        })?;
    // Every output is checked before the render, not after an hour of it.
    let stem = output_path
        .file_stem()
        .map_or("render".into(), |s| s.to_string_lossy().into_owned());
    let ext = if format == output::Format::Exr {
        "exr"
    } else {
        "png"
    };
    let aov_path = |name: &str| output_path.with_file_name(format!("{stem}-{name}.{ext}"));
    if args.aov_layers && (format != output::Format::Exr || args.aov.is_empty()) {
        anyhow::bail!("--aov-layers puts the --aov images into an .exr output: give both");
    }
    output::check_writable(&output_path)?;
    for kind in args.aov.iter().filter(|_| !args.aov_layers) {
        output::check_writable(&aov_path(kind.name()))?;
    }
    let camera = camera.with_aspect(width as f32 / height as f32);
    let tracer = drawloom_render::PathTracer::new(&scene, camera, settings);
    let pool = pool(args.threads)?;
    let start = std::time::Instant::now();
    let acc = pool.install(|| match args.time {
        Some(seconds) => render_for(&tracer, seconds, args.spp, args.denoise),
        None => render_all(&tracer, args.denoise),
    });
    // Samples a pixel: every pixel's, or their mean and range after a time-limited render
    // spent the last of its time where the noise was.
    let (fewest, most) = acc
        .pixel_samples()
        .iter()
        .fold((u32::MAX, 0), |(a, b), &c| (a.min(c), b.max(c)));
    let mean_spp = acc.mean_samples();
    let spp = if fewest == most {
        format!("{most}")
    } else {
        format!("{mean_spp:.1} ({fewest} to {most})")
    };
    let render_s = start.elapsed().as_secs_f64();
    let film = if args.denoise {
        drawloom_render::denoise(&acc.film(), &acc.aovs(), &acc.error_variance())
    } else {
        acc.film()
    };
    drop(acc);
    let tonemap = args.tonemap.curve();
    use drawloom_render::Tonemap;
    let save = |path: &Path, px: Vec<[f32; 3]>, scale: f32, tonemap: Tonemap| -> Result<()> {
        match format {
            // The exposure scales the linear values of an EXR as it does a PNG's.
            output::Format::Exr if scale != 1.0 => {
                let px: Vec<[f32; 3]> = px.iter().map(|p| p.map(|c| c * scale)).collect();
                output::save_exr(path, width, height, &px)
            }
            output::Format::Exr => output::save_exr(path, width, height, &px),
            _ => output::Image::from_radiance(width, height, &px, scale, tonemap).save_png(path),
        }
    };
    let scale = 2f32.powf(args.exposure);
    let beauty: Vec<[f32; 3]> = film.pixels.iter().map(|p| p.to_array()).collect();
    // At the pixel cap every copy counts: the film goes before the AOVs are made.
    drop(film);
    let aovs = (!args.aov.is_empty()).then(|| pool.install(|| tracer.aovs()));
    if args.aov_layers {
        let beauty: Vec<[f32; 3]> = beauty.iter().map(|p| p.map(|c| c * scale)).collect();
        let aovs = aovs.as_ref().expect("--aov-layers comes with --aov");
        let layers: Vec<(&str, Vec<[f32; 3]>)> = args
            .aov
            .iter()
            .map(|kind| (kind.name(), aov_pixels(aovs, *kind, format)))
            .collect();
        let mut all: Vec<(&str, &[[f32; 3]])> = vec![("", &beauty)];
        all.extend(layers.iter().map(|(n, px)| (*n, px.as_slice())));
        output::save_exr_layers(&output_path, width, height, &all)?;
    } else {
        save(&output_path, beauty, scale, tonemap)?;
        for kind in &args.aov {
            let aovs = aovs.as_ref().expect("made when asked for");
            // Data AOVs go out as their values, not as colours to be encoded.
            // (The albedo PNG follows the exposure, as a picture; in EXR it stays data.)
            let data_scale = if *kind == AovArg::Albedo && format == output::Format::Png {
                scale
            } else {
                1.0
            };
            // AOVs are data: never tone-mapped.
            save(
                &aov_path(kind.name()),
                aov_pixels(aovs, *kind, format),
                data_scale,
                Tonemap::Clamp,
            )?;
        }
    }
    if args.stats {
        output::note(&format!(
            "render {render_s:.3} s ({:.2} M samples/s), scene {load_s:.3} s, BVH {:.1} ms for {} triangles",
            (width * height) as f64 * mean_spp / render_s / 1e6,
            scene.bvh_seconds * 1e3,
            scene.triangles()
        ));
    }
    output::note(&format!(
        "wrote {} ({width}×{height}, {spp} spp)",
        output_path.display()
    ));
    Ok(())
}

/// `render`'s flags over the scene's (or the demo's) settings.
fn apply_overrides(args: &RenderArgs, settings: &mut drawloom_render::Settings) -> Result<()> {
    settings.width = args.width.unwrap_or(settings.width);
    settings.height = args.height.unwrap_or(settings.height);
    settings.spp = args.spp.unwrap_or(settings.spp);
    settings.max_depth = args.depth.unwrap_or(settings.max_depth);
    if args.mode == ModeArg::Direct {
        if args.depth.is_some_and(|d| d != 2) {
            anyhow::bail!("--mode direct is --depth 2; give one or the other");
        }
        settings.max_depth = 2;
    }
    settings.seed = args.seed.unwrap_or(settings.seed);
    if let Some(lod) = args.lod {
        settings.lod = lod == OnOff::On;
    }
    match args.filter {
        Some(FilterArg::Box) => settings.filter = drawloom_render::Filter::Box,
        Some(FilterArg::Gaussian) => {
            settings.filter = drawloom_render::Filter::Gaussian { sigma: 0.5 }
        }
        None => {}
    }
    Ok(())
}

/// One AOV's pixels as they are written in `format`: normals from `[−1, 1]` to `[0, 1]`, and
/// in PNG the values themselves (the sRGB encoding undone), except the albedo, a picture.
fn aov_pixels(a: &drawloom_render::Aovs, kind: AovArg, format: output::Format) -> Vec<[f32; 3]> {
    let px: Vec<[f32; 3]> = match kind {
        AovArg::Albedo => a.albedo.iter().map(|c| c.to_array()).collect(),
        AovArg::Normal => a
            .normal
            .iter()
            .map(|n| (*n * 0.5 + 0.5).to_array())
            .collect(),
        AovArg::Level => a.level.iter().map(|l| [*l; 3]).collect(),
    };
    if format == output::Format::Exr || kind == AovArg::Albedo {
        px
    } else {
        px.iter()
            .map(|p| p.map(drawloom_weave::color::srgb_to_linear))
            .collect()
    }
}

/// The draft's title, else its file's name, for a picture's header.
fn title_of(read: &ReadDraft, file: Option<&Path>) -> String {
    read.draft
        .text
        .title
        .clone()
        .filter(|t| !t.trim().is_empty())
        .or_else(|| {
            file.and_then(|f| f.file_name())
                .map(|n| n.to_string_lossy().into_owned())
        })
        .unwrap_or_else(|| "drawloom's example draft".into())
}

/// `drawloom bake`.
fn bake_command(args: BakeArgs) -> Result<()> {
    let dir = args.output.clone().unwrap_or_else(|| {
        let stem = args
            .file
            .as_deref()
            .and_then(|f| f.file_stem())
            .map_or("drawloom".into(), |s| s.to_string_lossy().into_owned());
        PathBuf::from(format!("{stem}-bake"))
    });
    let name = args
        .file
        .as_deref()
        .and_then(|f| f.file_stem())
        .map_or("drawloom".into(), |s| s.to_string_lossy().into_owned());
    let mesh = match &args.mesh {
        Some(p) => {
            let budget = drawloom_render::limits::TRIANGLES.value();
            let m = match p
                .extension()
                .and_then(|e| e.to_str())
                .map(str::to_ascii_lowercase)
                .as_deref()
            {
                Some("obj") => drawloom_render::Mesh::load_obj(p, budget),
                Some("gltf") | Some("glb") => drawloom_render::Mesh::load_gltf(p, budget),
                _ => anyhow::bail!("{}: --mesh takes an .obj, .gltf or .glb file", p.display()),
            }
            .with_context(|| format!("--mesh {}", p.display()))?;
            Some((m, args.mm_per_uv))
        }
        None => None,
    };
    let read = load_warning(args.file.as_deref())?;
    let weave = weave_of(&read.draft, &args.sett);
    let params = bsdf_tool::params(&args.params)?;
    let material = drawloom_cloth::ClothMaterial::new(&weave, params)?;
    let (w_mm, h_mm) = (
        material.maps().width_mm() * args.repeats[0] as f32,
        material.maps().height_mm() * args.repeats[1] as f32,
    );
    let (width, height) =
        drawloom_cloth::bake::BakeOptions::texture_size(w_mm, h_mm, usize::from(args.size));
    let options = drawloom_cloth::bake::BakeOptions {
        width,
        height,
        repeats: args.repeats,
        light: args.light,
        normal_samples: 3,
    };
    let start = std::time::Instant::now();
    let set = export::bake(&material, options);
    let opts = export::ExportOptions {
        depth: args.depth,
        exr: args.exr,
        glb: args.glb,
        transmission: args.transmission,
        mesh,
    };
    let written = export::write(&dir, &name, &set, &opts, &export::now_rfc3339())?;
    output::note(&format!(
        "baked {width}×{height} texels over {w_mm:.1} × {h_mm:.1} mm under {} in {:.1} s: {} files in {}; \
         the lobes' GGX fit is off by {:.1} % RMS on average ({:.1} % at worst)",
        export::light_name(args.light),
        start.elapsed().as_secs_f64(),
        written.len(),
        dir.display(),
        100.0 * set.fit.mean,
        100.0 * set.fit.worst
    ));
    Ok(())
}

/// `drawloom fabric`.
fn fabric_command(args: FabricArgs) -> Result<()> {
    let out = named_after(
        args.output.clone(),
        args.file.as_deref(),
        "drawloom-fabric.png",
        "-fabric.png",
    );
    output::format_of(&out, &[output::Format::Png])?;
    output::check_writable(&out)?;
    let (width, height) = (args.width, args.height);
    drawloom_render::limits::IMAGE_PIXELS
        .check((width * height) as u64)
        .with_context(|| format!("a fabric view of {width} × {height} is too large"))?;
    let read = load_warning(args.file.as_deref())?;
    let weave = weave_of(&read.draft, &args.sett);
    let params = bsdf_tool::params(&args.params)?;
    let side = Side::from_back(args.back);
    let area = fabric::area_mm(args.size, width, height)?;
    let (scene, camera) = fabric::scene(&weave, params, side, area)?;
    let settings = drawloom_render::Settings {
        width,
        height,
        spp: args.spp,
        // Cloth, table, lamp: light through the gaps and back is all that a flat view needs.
        max_depth: 4,
        ..drawloom_render::Settings::default()
    };
    let tracer = drawloom_render::PathTracer::new(
        &scene,
        camera.with_aspect(width as f32 / height as f32),
        settings,
    );
    let acc = pool(args.threads)?.install(|| render_all(&tracer, false));
    let film = acc.film();
    let pixels: Vec<[f32; 3]> = film.pixels.iter().map(|p| p.to_array()).collect();
    let cloth = fabric::turned(output::Image::from_radiance(
        width,
        height,
        &pixels,
        1.0,
        drawloom_render::Tonemap::Filmic,
    ));
    let title = title_of(&read, args.file.as_deref());
    let face = if args.back { "back" } else { "front" };
    let lines = [
        title,
        format!(
            "{face} · {} · {:.1} × {:.1} cm shown ({:.2} mm a pixel)",
            drawloom_draw::sett_text(&weave),
            area.x / 10.0,
            area.y / 10.0,
            area.x / width as f32
        ),
    ];
    let framed = fabric::framed(&cloth, area.x / width as f32, &lines);
    framed.save_png(&out)?;
    output::note(&format!(
        "wrote {} ({}×{} px, {} spp)",
        out.display(),
        framed.width,
        framed.height,
        acc.samples
    ));
    Ok(())
}

/// A progress bar on standard error when it is a terminal, hidden otherwise.
fn progress_bar(len: u64, template: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    bar
}

/// Every sample the settings ask for, in one pass (with the denoiser's guides where `guided`).
fn render_all(
    tracer: &drawloom_render::PathTracer<'_>,
    guided: bool,
) -> drawloom_render::Accumulator {
    let s = tracer.settings;
    let bar = progress_bar(
        s.height as u64,
        "rendering {bar:40} {pos}/{len} rows, {elapsed} (about {eta} left)",
    );
    let mut acc = drawloom_render::Accumulator::with_guides(s.width, s.height, guided);
    tracer.add_samples(&mut acc, s.spp.max(1) as u32, &|| bar.inc(1));
    bar.finish_and_clear();
    acc
}

/// Passes of samples until `seconds` are spent (or `cap` samples a pixel taken), with the
/// denoiser's guides where `guided`: one sample a pixel, then each pass doubles the count, so that
/// it stays a power of two (where Sobol points are best spread), while the time allows. From
/// [`ADAPT_FROM`] samples a pixel on, a pass that cannot double every pixel in the time left
/// doubles those whose mean is noisiest ([`drawloom_render::Accumulator::top_up`]), so that each
/// still holds a power of two: on the bench close-up at 160 × 120, 14 samples a pixel as 8 + 6 gave
/// 8.2 % relative RMSE against 4096 spp where 16 gave 6.0 %; in the same 0.22 s, 8.2 % before and
/// 6.0–6.2 % after. The image after any pass is each pixel's mean of its samples.
fn render_for(
    tracer: &drawloom_render::PathTracer<'_>,
    seconds: f32,
    cap: Option<usize>,
    guided: bool,
) -> drawloom_render::Accumulator {
    let s = tracer.settings;
    let cap = cap.unwrap_or(drawloom_render::limits::SPP.max as usize) as u32;
    let bar = progress_bar(
        (f64::from(seconds) * 10.0) as u64,
        "rendering {bar:40} {elapsed}/{msg}",
    );
    let start = std::time::Instant::now();
    let mut acc = drawloom_render::Accumulator::with_guides(s.width, s.height, guided);
    let pixels = (s.width * s.height) as u64;
    let mut pass = 0;
    loop {
        let elapsed = start.elapsed().as_secs_f64();
        let left = f64::from(seconds) - elapsed;
        let extra = if acc.samples == 0 {
            vec![1; pixels as usize]
        } else {
            // Pixel samples the time left holds, at the speed so far.
            let done = acc.mean_samples() * pixels as f64;
            let fit = (left / (elapsed / done).max(1e-12)).floor().max(0.0) as u64;
            if acc.samples < ADAPT_FROM {
                let count = ((fit / pixels) as u32)
                    .min(acc.samples)
                    .min(cap.saturating_sub(acc.samples));
                vec![count; pixels as usize]
            } else {
                acc.top_up(fit, cap)
            }
        };
        if extra.iter().all(|&e| e == 0) {
            break;
        }
        tracer.add_samples_to(&mut acc, &extra, &|| {});
        pass += 1;
        bar.set_position((start.elapsed().as_secs_f64() * 10.0) as u64);
        bar.set_message(format!(
            "{seconds} s: pass {pass}, {:.1} spp, noise {:.1} % of the mean",
            acc.mean_samples(),
            100.0 * acc.relative_noise()
        ));
    }
    bar.finish_and_clear();
    acc
}

/// Samples a pixel before a time-limited render spends what is left where the noise is: from
/// fewer, a pixel's estimate of its own noise is too rough to rank it by.
const ADAPT_FROM: u32 = 8;

/// `drawloom bsdf eval|plot`.
fn bsdf_command(action: BsdfAction) -> Result<()> {
    match action {
        BsdfAction::Eval {
            material: args,
            footprint,
            side,
            input,
        } => {
            let m = material(&args)?;
            let side = match side {
                SideArg::Front => Side::Front,
                SideArg::Back => Side::Back,
            };
            let stdout = std::io::stdout();
            let mut out = std::io::BufWriter::new(stdout.lock());
            match input {
                Some(path) => {
                    let bytes = drawloom_wif::file::read_regular(&path, 1 << 30)?;
                    let name = path.display().to_string();
                    bsdf_tool::eval(
                        &m,
                        side,
                        footprint,
                        &mut std::io::Cursor::new(bytes),
                        &name,
                        &mut out,
                    )?;
                }
                None => {
                    let stdin = std::io::stdin();
                    bsdf_tool::eval(&m, side, footprint, &mut stdin.lock(), "<stdin>", &mut out)?;
                }
            }
            std::io::Write::flush(&mut out).context("writing to standard output")?;
        }
        BsdfAction::Plot {
            material: args,
            output: dir,
            theta_i,
        } => {
            let m = material(&args)?;
            let written = bsdf_tool::plot(&m, theta_i.to_radians(), &dir)?;
            output::note(&format!(
                "wrote {} plots to {}",
                written.len(),
                dir.display()
            ));
        }
    }
    Ok(())
}

/// `drawloom gallery`.
fn gallery_command(
    only: Vec<String>,
    quick: bool,
    scenes: PathBuf,
    images: PathBuf,
    doc: Option<PathBuf>,
    json: bool,
    threads: Option<usize>,
) -> Result<()> {
    let names: Vec<String> = if only.is_empty() {
        gallery::NAMES.iter().map(|s| s.to_string()).collect()
    } else {
        only
    };
    output::create_folder(&images)?;
    let opts = gallery::Options {
        scenes,
        images: images.clone(),
        quick,
    };
    let pool = pool(threads)?;
    let mut reports = Vec::new();
    for name in &names {
        let report = pool.install(|| gallery::run(name, &opts))?;
        if json {
            output::stdout(&format!("{}\n", serde_json::to_string(&report)?))?;
        } else {
            let mut text = format!("{} ({:.1} s)\n", report.title, report.seconds);
            for c in &report.checks {
                text += &format!("  {} {}\n", if c.pass { "pass" } else { "FAIL" }, c.what);
            }
            output::stdout(&text)?;
        }
        reports.push(report);
    }
    let doc = doc.or_else(|| (!quick).then(|| PathBuf::from("docs/gallery.md")));
    if let Some(doc) = doc {
        let command = if names.len() == gallery::NAMES.len() {
            "cargo run --release -- gallery".to_string()
        } else {
            format!(
                "cargo run --release -- gallery --only {}",
                names.join(" --only ")
            )
        };
        gallery::write_doc(&doc, &images, &reports, &command)?;
        output::note(&format!("wrote {}", doc.display()));
    }
    let failed: Vec<&str> = reports
        .iter()
        .filter(|r| !r.passed())
        .map(|r| r.name.as_str())
        .collect();
    if !failed.is_empty() {
        anyhow::bail!("checks failed: {}", failed.join(", "));
    }
    Ok(())
}

/// `drawloom maps`.
fn maps_command(file: Option<&Path>, dir: &Path, sett: &SettArgs) -> Result<()> {
    let read = load_warning(file)?;
    let weave = weave_of(&read.draft, sett);
    let maps = drawloom_weave::WeaveMaps::new(&weave);
    let written = maps_image::write_all(&maps, dir, weave.ends().max(weave.picks()))
        .with_context(|| format!("writing maps to {}", dir.display()))?;
    output::note(&format!(
        "wrote {} images ({} levels) to {}",
        written.len(),
        maps.levels().len(),
        dir.display()
    ));
    Ok(())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Info { file, json, sett } => info_command(&file, json, &sett),
        Command::Draft(args) => draft_command(args),
        Command::Render(args) => render_command(args),
        Command::Fabric(args) => fabric_command(args),
        Command::Bake(args) => bake_command(args),
        Command::Serve { file, port, root } => {
            let root = serve::root(root.as_deref())?;
            let initial = match file {
                Some(f) => {
                    // Read as every command reads a draft, so a bad one is refused here too.
                    load_warning(Some(&f))?;
                    Some(
                        std::fs::read(&f)
                            .with_context(|| format!("{}: cannot read", f.display()))?,
                    )
                }
                None => None,
            };
            serve::serve(root, port, initial)
        }
        Command::Bsdf { action } => bsdf_command(action),
        Command::Gallery {
            only,
            quick,
            scenes,
            output,
            doc,
            json,
            threads,
        } => gallery_command(only, quick, scenes, output, doc, json, threads),
        Command::Maps { file, output, sett } => {
            let output = named_after(output, file.as_deref(), "drawloom-maps", "-maps");
            maps_command(file.as_deref(), &output, &sett)
        }
        Command::Diff {
            image,
            reference,
            json,
        } => diff_command(&image, &reference, json),
        Command::Params { json } => params_command(json),
    }
}

/// `drawloom params`.
fn params_command(json: bool) -> Result<()> {
    let rows = drawloom_cloth::parameter_rows();
    if json {
        let list: Vec<serde_json::Value> = rows
            .iter()
            .map(|r| {
                serde_json::json!({
                    "name": r.name,
                    "yarn": r.yarn,
                    "default": r.default,
                    "range": r.range,
                    "meaning": r.meaning,
                    "paper": r.paper,
                })
            })
            .collect();
        return output::stdout(&format!("{}\n", serde_json::to_string_pretty(&list)?));
    }
    let mut text = String::from(
        "Cloth parameters: --param NAME=VALUE, or params = { NAME = VALUE } in a scene.\n\
         A yarn's (marked yarn) sets both yarns; warp.NAME or weft.NAME sets one. yarn, warp\n\
         and weft take a preset: cotton, linen, silk, wool or polyester.\n\n",
    );
    for r in &rows {
        use std::fmt::Write as _;
        let _ = writeln!(
            text,
            "{}{}  default {}, {}  [{}]",
            r.name,
            if r.yarn { " (yarn)" } else { "" },
            r.default,
            r.range,
            r.paper.replace('`', "")
        );
        let mut line = String::from("   ");
        for word in r.meaning.replace('`', "").split_whitespace() {
            if line.len() + word.len() > 92 {
                let _ = writeln!(text, "{line}");
                line = String::from("   ");
            }
            line.push(' ');
            line.push_str(word);
        }
        let _ = writeln!(text, "{line}\n");
    }
    output::stdout(&text)
}

/// `drawloom diff`.
fn diff_command(image: &Path, reference: &Path, json: bool) -> Result<()> {
    let read = |path: &Path| -> Result<(usize, usize, Vec<drawloom_cloth::Rgb>)> {
        let bytes = drawloom_wif::file::read_regular(
            path,
            drawloom_render::limits::MAP_FILE_BYTES.value(),
        )?;
        drawloom_render::envmap::read_rgb_exr(&bytes)
            .with_context(|| format!("{}: not an RGB EXR", path.display()))
    };
    let (w, h, a) = read(image)?;
    let (rw, rh, b) = read(reference)?;
    if (w, h) != (rw, rh) {
        anyhow::bail!(
            "{} is {w} × {h} and {} is {rw} × {rh}: images of one size compare",
            image.display(),
            reference.display()
        );
    }
    let (mut se, mut sum, mut n) = (0f64, 0f64, 0usize);
    for (p, q) in a.iter().zip(&b) {
        if !(p.is_finite() && q.is_finite()) {
            anyhow::bail!("a pixel is not finite: {p} against {q}");
        }
        for k in 0..3 {
            se += f64::from(p[k] - q[k]).powi(2);
            sum += f64::from(q[k]);
            n += 1;
        }
    }
    let n = n.max(1) as f64;
    let rmse = (se / n).sqrt();
    let mean = sum / n;
    let relative = if mean > 0.0 { rmse / mean } else { 0.0 };
    if json {
        output::stdout(&format!(
            "{{\"rmse\": {rmse:.6e}, \"reference_mean\": {mean:.6e}, \"relative_rmse\": {relative:.6e}, \"pixels\": {}}}\n",
            w * h
        ))?;
    } else {
        output::stdout(&format!(
            "RMSE {rmse:.5} ({:.2} % of the reference's mean {mean:.4}) over {w} × {h} pixels\n",
            100.0 * relative
        ))?;
    }
    Ok(())
}

fn main() -> ExitCode {
    // First, before any thread starts: the signal mask is inherited.
    output::install_signal_cleanup();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout; a closed stdout or stderr is not a panic.
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    // The last net: a panic anywhere (ours or a dependency's) becomes one line that says it
    // is a bug, and exit status 70 (EX_SOFTWARE). The hostile suite checks it is never needed.
    std::panic::set_hook(Box::new(|info| {
        let location = info
            .location()
            .map_or(String::new(), |l| format!(" at {}:{}", l.file(), l.line()));
        let message = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_default();
        output::note(&format!(
            "drawloom: internal error: {message}{location}; this is a bug, please report it"
        ));
    }));
    let result = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(cli))) {
        Ok(result) => result,
        Err(_) => return ExitCode::from(70),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // A reader that stopped reading (`| head`) ends the program quietly, as Unix tools do.
        Err(e) if output::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            output::note(&format!("drawloom: error: {e:#}"));
            ExitCode::FAILURE
        }
    }
}
