//! `drawloom`: woven cloth from weaving drafts.
//!
//! - `drawloom info FILE [--json]`: what the draft is, its colours, density, floats, warnings.
//! - `drawloom draft [FILE] [-o draft.png] [--back] [--cell N]`: the draft as weaving programs
//!   draw it; with no FILE, the built-in example draft.
//! - `drawloom maps [FILE] -o DIR`: the weave maps (colour front and back, grammar, gaps) at
//!   every mip level, and a contact sheet of them all.

mod draft_image;
mod info;
mod maps_image;
mod output;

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
