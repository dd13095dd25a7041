//! `drawloom`: woven cloth from weaving drafts.
//!
//! - `drawloom info FILE [--json]`: what the draft is, its colours, density, floats, warnings.
//! - `drawloom draft [FILE] [-o draft.png] [--back] [--cell N]`: the draft as weaving programs
//!   draw it; with no FILE, the built-in example draft.
//! - `drawloom render [FILE.wif]`: the demo scene (a draped cloth) with the built-in draft or
//!   the one given, path traced.
//! - `drawloom bsdf eval|plot [FILE]`: the cloth BSDF for material work and debugging.
//! - `drawloom maps [FILE] -o DIR`: the weave maps (colour front and back, grammar, gaps) at
//!   every mip level, and a contact sheet of them all.

mod bsdf_tool;
mod demo;
mod draft_image;
mod gallery;
mod info;
mod maps_image;
mod output;
mod thresholds;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use drawloom_weave::{Side, Weave, WeaveOptions};
use drawloom_wif::{Limits, ReadDraft};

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
    Info {
        /// The WIF file.
        file: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Draw the draft: threading, tie-up, treadling or lift plan, colours and drawdown.
    Draft {
        /// The WIF file; the built-in example draft when left out.
        file: Option<PathBuf>,
        /// Output PNG.
        #[arg(short, long, default_value = "drawloom-draft.png")]
        output: PathBuf,
        /// Draw the back of the cloth.
        #[arg(long)]
        back: bool,
        /// Pixels per cell (automatic when left out).
        #[arg(long, value_parser = clap::value_parser!(u16).range(1..=64))]
        cell: Option<u16>,
    },
    /// Render the demo scene (a draped cloth) with the built-in draft, FILE.wif's draft on the
    /// demo scene, or a SCENE.toml.
    Render {
        /// A WIF draft to put on the demo scene, or a TOML scene; the demo when left out.
        file: Option<PathBuf>,
        /// Output PNG.
        #[arg(short, long, default_value = "drawloom-demo.png")]
        output: PathBuf,
        /// Image width (the scene's, else 720).
        #[arg(long)]
        width: Option<usize>,
        /// Image height (the scene's, else 576).
        #[arg(long)]
        height: Option<usize>,
        /// Samples per pixel (the scene's, else 16).
        #[arg(long)]
        spp: Option<usize>,
        /// Longest path in segments, as Mitsuba's max_depth (the scene's, else 3).
        #[arg(long)]
        depth: Option<usize>,
        /// Seed (the scene's, else 0).
        #[arg(long)]
        seed: Option<u64>,
        /// Exposure in stops.
        #[arg(long, default_value_t = 0.0)]
        exposure: f32,
        /// Worker threads (all cores when left out).
        #[arg(long)]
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
        /// A cloth parameter, `NAME=VALUE` (repeatable).
        #[arg(long = "param", value_name = "NAME=VALUE")]
        params: Vec<String>,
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
        /// Worker threads (all cores when left out).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Write the weave maps (front and back colour, grammar, gaps) for every mip level, and a
    /// contact sheet of them all.
    Maps {
        /// The WIF file; the built-in example draft when left out.
        file: Option<PathBuf>,
        /// Output folder.
        #[arg(short, long, default_value = "drawloom-maps")]
        output: PathBuf,
    },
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
        /// Footprint radius in millimetres (it picks close-up, distant or the blend).
        #[arg(long, default_value_t = 0.01)]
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
        /// Angle of the light from the normal, degrees.
        #[arg(long, default_value_t = 45.0)]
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

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Info { file, json } => {
            let read = load(Some(&file))?;
            let weave = Weave::from_draft(&read.draft, &WeaveOptions::default());
            if json {
                println!("{}", info::json(&read, &weave)?);
            } else {
                print!("{}", info::text(&read, &weave));
            }
        }
        Command::Draft {
            file,
            output,
            back,
            cell,
        } => {
            let read = load_warning(file.as_deref())?;
            let weave = Weave::from_draft(&read.draft, &WeaveOptions::default());
            let style = draft_image::DraftStyle {
                cell: cell.map(usize::from),
                side: if back { Side::Back } else { Side::Front },
            };
            let image = draft_image::draw(&read.draft, &weave, &style);
            image
                .save_png(&output)
                .with_context(|| format!("writing {}", output.display()))?;
            eprintln!(
                "wrote {} ({}×{} px)",
                output.display(),
                image.width,
                image.height
            );
        }
        Command::Render {
            file,
            output,
            width,
            height,
            spp,
            depth,
            seed,
            exposure,
            threads,
            stats,
            mode,
            filter,
            lod,
            aov,
            params,
        } => {
            let is_scene = file.as_ref().is_some_and(|f| {
                f.extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("toml"))
            });
            let load = std::time::Instant::now();
            let defaults = drawloom_render::Settings::default();
            let (mut scene, mut settings) = if is_scene {
                if !params.is_empty() {
                    anyhow::bail!(
                        "--param is for the demo; a scene file sets its materials' params"
                    );
                }
                let loaded = drawloom_render::load_scene(file.as_deref().expect("a scene file"))?;
                (loaded.scene, loaded.settings)
            } else {
                let read = load_warning(file.as_deref())?;
                let params = bsdf_tool::params(&params)?;
                (demo::scene(&read.draft, params, 1.0)?, defaults)
            };
            let load_s = load.elapsed().as_secs_f64();
            settings.width = width.unwrap_or(settings.width);
            settings.height = height.unwrap_or(settings.height);
            settings.spp = spp.unwrap_or(settings.spp);
            settings.max_depth = depth.unwrap_or(settings.max_depth);
            if mode == ModeArg::Direct {
                if depth.is_some_and(|d| d != 2) {
                    anyhow::bail!("--mode direct is --depth 2; give one or the other");
                }
                settings.max_depth = 2;
            }
            settings.seed = seed.unwrap_or(settings.seed);
            if let Some(lod) = lod {
                settings.lod = lod == OnOff::On;
            }
            match filter {
                Some(FilterArg::Box) => settings.filter = drawloom_render::Filter::Box,
                Some(FilterArg::Gaussian) => {
                    settings.filter = drawloom_render::Filter::Gaussian { sigma: 0.5 }
                }
                None => {}
            }
            let (width, height, spp) = (settings.width, settings.height, settings.spp);
            if !(1..=16384).contains(&width)
                || !(1..=16384).contains(&height)
                || spp == 0
                || settings.max_depth == 0
            {
                anyhow::bail!("--width/--height must be 1..16384, --spp and --depth at least 1");
            }
            scene.camera = scene.camera.with_aspect(width as f32 / height as f32);
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or(0))
                .build()
                .context("starting the worker threads")?;
            use std::io::IsTerminal;
            let bar = if std::io::stderr().is_terminal() {
                indicatif::ProgressBar::new(height as u64)
            } else {
                indicatif::ProgressBar::hidden()
            };
            let start = std::time::Instant::now();
            let film = pool.install(|| scene.render_with_progress(&settings, &|| bar.inc(1)));
            let render_s = start.elapsed().as_secs_f64();
            bar.finish_and_clear();
            let exr = output
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
            let save =
                |path: &Path, w: usize, h: usize, px: Vec<[f32; 3]>, scale: f32| -> Result<()> {
                    if exr {
                        output::save_exr(path, w, h, &px)
                    } else {
                        output::Image::from_linear(w, h, &px, scale).save_png(path)
                    }
                    .with_context(|| format!("writing {}", path.display()))
                };
            let scale = 2f32.powf(exposure);
            save(
                &output,
                film.width,
                film.height,
                film.pixels.iter().map(|p| p.to_array()).collect(),
                scale,
            )?;
            if !aov.is_empty() {
                let a = pool.install(|| scene.aovs(width, height));
                let stem = output
                    .file_stem()
                    .map_or("render".into(), |s| s.to_string_lossy().into_owned());
                let ext = if exr { "exr" } else { "png" };
                for kind in &aov {
                    let (name, px): (&str, Vec<[f32; 3]>) = match kind {
                        AovArg::Albedo => {
                            ("albedo", a.albedo.iter().map(|c| c.to_array()).collect())
                        }
                        // Normals map [−1, 1] to [0, 1]; as data, not as a colour.
                        AovArg::Normal => (
                            "normal",
                            a.normal
                                .iter()
                                .map(|n| (*n * 0.5 + 0.5).to_array())
                                .collect(),
                        ),
                        AovArg::Level => ("level", a.level.iter().map(|l| [*l; 3]).collect()),
                    };
                    let path = output.with_file_name(format!("{stem}-{name}.{ext}"));
                    // Data AOVs go out as their values, not as colours to be encoded.
                    let data_scale = if *kind == AovArg::Albedo { scale } else { 1.0 };
                    let px = if exr || *kind == AovArg::Albedo {
                        px
                    } else {
                        // Undo the sRGB encoding so PNG stores the value itself.
                        px.iter()
                            .map(|p| p.map(drawloom_weave::color::srgb_to_linear))
                            .collect()
                    };
                    save(&path, width, height, px, data_scale)?;
                }
            }
            if stats {
                eprintln!(
                    "render {render_s:.3} s ({:.2} M samples/s), scene {load_s:.3} s, BVH {:.1} ms for {} triangles",
                    (width * height * spp) as f64 / render_s / 1e6,
                    scene.bvh_seconds * 1e3,
                    scene.triangles()
                );
            }
            eprintln!("wrote {} ({width}×{height}, {spp} spp)", output.display());
        }
        Command::Bsdf { action } => match action {
            BsdfAction::Eval {
                material: args,
                footprint,
                side,
                input,
            } => {
                if !(footprint.is_finite() && footprint > 0.0) {
                    anyhow::bail!(
                        "--footprint {footprint}: expected a positive number of millimetres"
                    );
                }
                let m = material(&args)?;
                let side = match side {
                    SideArg::Front => Side::Front,
                    SideArg::Back => Side::Back,
                };
                let stdout = std::io::stdout();
                let mut out = std::io::BufWriter::new(stdout.lock());
                match input {
                    Some(path) => {
                        let f = std::fs::File::open(&path)
                            .with_context(|| format!("{}: cannot open", path.display()))?;
                        let name = path.display().to_string();
                        bsdf_tool::eval(
                            &m,
                            side,
                            footprint,
                            &mut std::io::BufReader::new(f),
                            &name,
                            &mut out,
                        )?;
                    }
                    None => {
                        let stdin = std::io::stdin();
                        bsdf_tool::eval(
                            &m,
                            side,
                            footprint,
                            &mut stdin.lock(),
                            "<stdin>",
                            &mut out,
                        )?;
                    }
                }
            }
            BsdfAction::Plot {
                material: args,
                output,
                theta_i,
            } => {
                if !(0.0..90.0).contains(&theta_i) {
                    anyhow::bail!("--theta-i {theta_i}: expected degrees in [0, 90)");
                }
                let m = material(&args)?;
                let written = bsdf_tool::plot(&m, theta_i.to_radians(), &output)?;
                eprintln!("wrote {} plots to {}", written.len(), output.display());
            }
        },
        Command::Gallery {
            only,
            quick,
            scenes,
            output,
            doc,
            json,
            threads,
        } => {
            let names: Vec<String> = if only.is_empty() {
                gallery::NAMES.iter().map(|s| s.to_string()).collect()
            } else {
                only
            };
            std::fs::create_dir_all(&output)
                .with_context(|| format!("{}: cannot create", output.display()))?;
            let opts = gallery::Options {
                scenes,
                images: output.clone(),
                quick,
            };
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads.unwrap_or(0))
                .build()
                .context("starting the worker threads")?;
            let mut reports = Vec::new();
            for name in &names {
                let report = pool.install(|| gallery::run(name, &opts))?;
                if json {
                    println!("{}", serde_json::to_string(&report)?);
                } else {
                    println!("{} ({:.1} s)", report.title, report.seconds);
                    for c in &report.checks {
                        println!("  {} {}", if c.pass { "pass" } else { "FAIL" }, c.what);
                    }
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
                gallery::write_doc(&doc, &output, &reports, &command)?;
                eprintln!("wrote {}", doc.display());
            }
            let failed: Vec<&str> = reports
                .iter()
                .filter(|r| !r.passed())
                .map(|r| r.name.as_str())
                .collect();
            if !failed.is_empty() {
                anyhow::bail!("checks failed: {}", failed.join(", "));
            }
        }
        Command::Maps { file, output } => {
            let read = load_warning(file.as_deref())?;
            let weave = Weave::from_draft(&read.draft, &WeaveOptions::default());
            let maps = drawloom_weave::WeaveMaps::new(&weave);
            let written = maps_image::write_all(&maps, &output, weave.ends().max(weave.picks()))
                .with_context(|| format!("writing maps to {}", output.display()))?;
            eprintln!(
                "wrote {} images ({} levels) to {}",
                written.len(),
                maps.levels().len(),
                output.display()
            );
        }
    }
    Ok(())
}

/// [`load`], printing the reader's warnings to stderr.
fn load_warning(file: Option<&Path>) -> Result<ReadDraft> {
    let read = load(file)?;
    let name = file.map_or("<built-in example>".into(), |p| p.display().to_string());
    for w in &read.warnings {
        eprintln!("{name}: warning: {w}");
    }
    Ok(read)
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drawloom: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
