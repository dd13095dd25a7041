//! Writing outputs safely.
//!
//! - Atomically: a temporary file in the same folder, then a rename, so a crash, an error or
//!   a signal never leaves half an image where the user expects one.
//! - Only over a regular file or nothing: a symlink, a FIFO, a device or a folder at the path
//!   is refused, and so is a read-only file and any file this run read as an input.
//! - A replaced file keeps its permissions.
//! - The temporary name is short and fixed in length (`.drawloom-PID-N.tmp`), so it fits
//!   wherever the output's own name fits; it is removed on every error path, and on SIGINT,
//!   SIGTERM and SIGHUP by [`install_signal_cleanup`].
//! - The extension chooses the format; one drawloom does not write is an error.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};
use drawloom_render::Tonemap;

/// An image format drawloom writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit sRGB PNG.
    Png,
    /// 32-bit float linear OpenEXR.
    Exr,
    /// Scalable vector graphics, with real text (drawings only).
    Svg,
}

/// The format `path`'s extension names, among `allowed`.
pub fn format_of(path: &Path, allowed: &[Format]) -> Result<Format> {
    let names = allowed
        .iter()
        .map(|f| match f {
            Format::Png => ".png",
            Format::Exr => ".exr",
            Format::Svg => ".svg",
        })
        .collect::<Vec<_>>()
        .join(" or ");
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    let format = match ext.as_deref() {
        Some("png") => Format::Png,
        Some("exr") => Format::Exr,
        Some("svg") => Format::Svg,
        Some(other) => bail!(
            "{}: drawloom does not write .{other} files; name the output {names}",
            path.display()
        ),
        None => bail!(
            "{}: the output has no extension; name it {names}",
            path.display()
        ),
    };
    if !allowed.contains(&format) {
        bail!(
            "{}: this output is written as {names}, not .{}",
            path.display(),
            ext.unwrap_or_default()
        );
    }
    Ok(format)
}

/// Refuse, before any work, an output path that could not be written: one that is not a
/// regular file, is read-only, or is an input.
pub fn check_writable(path: &Path) -> Result<()> {
    check_target(path).map(|_| ())
}

/// Temporary files being written, removed by the signal handler.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
static NEXT_TEMPORARY: AtomicUsize = AtomicUsize::new(0);

fn remember(path: &Path) {
    if let Ok(mut t) = TEMPORARIES.lock() {
        t.push(path.to_path_buf());
    }
}

fn forget(path: &Path) {
    if let Ok(mut t) = TEMPORARIES.lock() {
        t.retain(|p| p != path);
    }
}

/// Block SIGINT, SIGTERM and SIGHUP in every thread and wait for them in one of its own,
/// which removes the temporary files being written and then dies of the same signal (so the
/// exit status still says which). Call before any other thread starts: threads inherit the
/// mask.
pub fn install_signal_cleanup() {
    #[cfg(unix)]
    // SAFETY: sigset_t is plain data initialised by sigemptyset; the calls are given valid
    // pointers, and the waiting thread owns its copy of the set.
    unsafe {
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        for s in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            libc::sigaddset(&mut set, s);
        }
        if libc::pthread_sigmask(libc::SIG_BLOCK, &set, std::ptr::null_mut()) != 0 {
            return;
        }
        let spawned = std::thread::Builder::new()
            .name("signals".into())
            .spawn(move || {
                let mut signal = 0;
                while libc::sigwait(&set, &mut signal) != 0 {}
                let paths = TEMPORARIES.lock().map(|t| t.clone()).unwrap_or_default();
                for p in paths {
                    let _ = std::fs::remove_file(p);
                }
                libc::signal(signal, libc::SIG_DFL);
                libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut());
                libc::raise(signal);
                // Not reached unless the signal is ignored; exit as a shell would report it.
                std::process::exit(128 + signal);
            });
        if spawned.is_err() {
            libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut());
        }
    }
}

/// What is at `path` now, if anything, refused unless it is a regular file this run may
/// replace.
fn check_target(path: &Path) -> Result<Option<std::fs::Metadata>> {
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e).with_context(|| format!("{}: cannot check", path.display())),
    };
    let t = meta.file_type();
    if t.is_symlink() {
        bail!(
            "{}: is a symbolic link; drawloom replaces only regular files",
            path.display()
        );
    }
    if t.is_dir() {
        bail!("{}: is a folder", path.display());
    }
    if !t.is_file() {
        bail!(
            "{}: is a FIFO, a device or a socket; drawloom replaces only regular files",
            path.display()
        );
    }
    if drawloom_wif::file::was_read(&meta) {
        bail!(
            "{}: is an input of this run; writing there would destroy it",
            path.display()
        );
    }
    if meta.permissions().readonly() {
        bail!("{}: is read-only", path.display());
    }
    Ok(Some(meta))
}

/// A temporary path beside `path` (same folder, so the rename stays on one file system).
fn temporary_beside(path: &Path) -> Result<PathBuf> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if path.file_name().is_none() {
        bail!("{}: not a file name", path.display());
    }
    let n = NEXT_TEMPORARY.fetch_add(1, Ordering::Relaxed);
    Ok(dir.join(format!(".drawloom-{}-{n}.tmp", std::process::id())))
}

/// Write `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let existing = check_target(path)?;
    let tmp = temporary_beside(path)?;
    remember(&tmp);
    let result = (|| -> Result<()> {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .with_context(|| format!("{}: cannot create a file beside it", path.display()))?;
        f.write_all(bytes)
            .and_then(|_| f.sync_all())
            .with_context(|| format!("{}: cannot write", path.display()))?;
        if let Some(meta) = &existing {
            std::fs::set_permissions(&tmp, meta.permissions())
                .with_context(|| format!("{}: cannot keep its permissions", path.display()))?;
        }
        // Checked again: something may have appeared at the path while the image was made.
        check_target(path)?;
        std::fs::rename(&tmp, path)
            .with_context(|| format!("{}: cannot rename into place", path.display()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    forget(&tmp);
    result
}

/// Create the folder `dir` (and its parents) for outputs, refusing a path that is something
/// other than a folder.
pub fn create_folder(dir: &Path) -> Result<()> {
    // Something is there, and it is not a folder (nor a link to one).
    let exists_as_other = std::fs::symlink_metadata(dir).is_ok() && !dir.is_dir();
    if exists_as_other {
        bail!("{}: exists and is not a folder", dir.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))
}

/// An 8-bit RGB image (drawloom-draw's raster, which the labels draw on).
pub use drawloom_draw::Raster as Image;

/// What the command does with a picture besides drawing on it: make one from radiance, and
/// encode it as PNG.
pub trait ImageFile: Sized {
    /// Linear radiance, scaled by `scale` (the exposure), tone-mapped by `tonemap`, encoded
    /// as 8-bit sRGB.
    fn from_radiance(
        width: usize,
        height: usize,
        pixels: &[[f32; 3]],
        scale: f32,
        tonemap: Tonemap,
    ) -> Self;

    /// Encode as an sRGB PNG.
    fn to_png(&self) -> Result<Vec<u8>>;

    /// Write as an sRGB PNG, atomically.
    fn save_png(&self, path: &Path) -> Result<()>;
}

impl ImageFile for Image {
    fn from_radiance(
        width: usize,
        height: usize,
        pixels: &[[f32; 3]],
        scale: f32,
        tonemap: Tonemap,
    ) -> Image {
        Image {
            width,
            height,
            pixels: pixels
                .iter()
                .map(|p| {
                    let c = tonemap.apply(drawloom_cloth::Rgb::from(p.map(|c| c * scale)));
                    drawloom_weave::color::linear_to_srgb8(c.to_array())
                })
                .collect(),
        }
    }

    fn to_png(&self) -> Result<Vec<u8>> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
            let mut w = enc.write_header().context("PNG header")?;
            w.write_image_data(self.pixels.as_flattened())
                .context("PNG data")?;
        }
        Ok(out)
    }

    fn save_png(&self, path: &Path) -> Result<()> {
        format_of(path, &[Format::Png])?;
        write_atomic(path, &self.to_png()?)
    }
}

/// Linear RGB pixels as a float EXR, in memory, ZIP-compressed.
pub fn encode_exr(width: usize, height: usize, pixels: &[[f32; 3]]) -> Result<Vec<u8>> {
    encode_exr_layers(width, height, &[("", pixels)])
}

/// Several RGB layers of one size as one float EXR, in memory: the layer named `""` as the
/// `R`, `G`, `B` every reader shows, each other as `NAME.R`, `NAME.G`, `NAME.B` (the naming
/// Blender, Nuke and Mitsuba read as layers). Lossless ZIP compression in blocks of 16 lines:
/// a render's noise defeats run-length coding, and ZIP roughly halves a float image.
pub fn encode_exr_layers(
    width: usize,
    height: usize,
    layers: &[(&str, &[[f32; 3]])],
) -> Result<Vec<u8>> {
    use exr::prelude::{
        AnyChannel, AnyChannels, Encoding, FlatSamples, Image as ExrImage, Layer, LayerAttributes,
        WritableImage,
    };
    let mut channels: exr::prelude::SmallVec<[AnyChannel<FlatSamples>; 4]> = Default::default();
    for (name, pixels) in layers {
        if pixels.len() != width * height {
            bail!(
                "an EXR layer `{name}` of {} pixels for a {width} × {height} image",
                pixels.len()
            );
        }
        for (k, c) in ["R", "G", "B"].iter().enumerate() {
            let full = if name.is_empty() {
                c.to_string()
            } else {
                format!("{name}.{c}")
            };
            let samples: Vec<f32> = pixels.iter().map(|p| p[k]).collect();
            channels.push(AnyChannel::new(full.as_str(), FlatSamples::F32(samples)));
        }
    }
    let layer = Layer::new(
        (width, height),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels),
    );
    let mut out = std::io::Cursor::new(Vec::new());
    ExrImage::from_layer(layer)
        .write()
        .to_buffered(&mut out)
        .context("encoding the EXR")?;
    Ok(out.into_inner())
}

/// Write linear RGB pixels as a float EXR, atomically.
pub fn save_exr(path: &Path, width: usize, height: usize, pixels: &[[f32; 3]]) -> Result<()> {
    format_of(path, &[Format::Exr])?;
    write_atomic(path, &encode_exr(width, height, pixels)?)
}

/// Write several RGB layers as one float EXR (see [`encode_exr_layers`]), atomically.
pub fn save_exr_layers(
    path: &Path,
    width: usize,
    height: usize,
    layers: &[(&str, &[[f32; 3]])],
) -> Result<()> {
    format_of(path, &[Format::Exr])?;
    write_atomic(path, &encode_exr_layers(width, height, layers)?)
}

/// Whether `e` is, at its root, a write to a closed pipe.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Write `text` to standard output; the error (a closed pipe, a full device) is returned,
/// not a panic as `print!` gives.
pub fn stdout(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())
        .and_then(|_| out.flush())
        .context("writing to standard output")
}

/// Write a line to standard error. A failed standard error must not turn a finished job
/// into a failure, so its errors are dropped.
pub fn note(text: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{text}");
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("drawloom-out-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = scratch("atomic");
        let p = dir.join("a.bin");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().collect();
        assert_eq!(names.len(), 1);
        assert!(write_atomic(&dir.join("missing/x.bin"), b"x").is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn only_regular_writable_files_are_replaced_and_keep_their_mode() {
        use std::os::unix::fs::PermissionsExt;
        let dir = scratch("targets");
        let p = dir.join("a.png");
        std::fs::write(&p, b"old").unwrap();
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_atomic(&p, b"new").unwrap();
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
        let link = dir.join("link.png");
        std::os::unix::fs::symlink(&p, &link).unwrap();
        let e = write_atomic(&link, b"x").unwrap_err();
        assert!(e.to_string().contains("symbolic link"), "{e}");
        assert!(write_atomic(&dir, b"x").is_err());
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o440)).unwrap();
        // Root may write anything, so the read-only check is drawloom's own.
        let e = write_atomic(&p, b"x").unwrap_err();
        assert!(e.to_string().contains("read-only"), "{e}");
        assert!(
            write_atomic(Path::new("/dev/null"), b"x")
                .unwrap_err()
                .to_string()
                .contains("device")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_extension_chooses_the_format() {
        let both = [Format::Png, Format::Exr];
        assert_eq!(format_of(Path::new("a.PNG"), &both).unwrap(), Format::Png);
        assert_eq!(format_of(Path::new("a.exr"), &both).unwrap(), Format::Exr);
        assert!(format_of(Path::new("a.jpg"), &both).is_err());
        assert!(format_of(Path::new("a"), &both).is_err());
        assert!(format_of(Path::new("a.exr"), &[Format::Png]).is_err());
    }
}
