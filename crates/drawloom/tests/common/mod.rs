//! What the whole-program tests that drive Node.js and Chromium share.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The repository's root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Whether Node.js and the npm packages `packages` (in `tests/gltf/node_modules`) are here, and
/// Chromium too when `chromium`; with `extra` paths (relative to the repository) that must exist.
/// Where something is missing the check is skipped with a line saying so, unless
/// `DRAWLOOM_REQUIRE_NODE_TOOLS` is set (CI sets it), where the test fails instead.
pub fn node_tools(what: &str, packages: &[&str], chromium: bool, extra: &[&str]) -> bool {
    let modules = repo().join("tests/gltf/node_modules");
    let browser = std::env::var("CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into());
    let have = packages.iter().all(|p| modules.join(p).is_dir())
        && (!chromium || Path::new(&browser).exists())
        && extra.iter().all(|p| repo().join(p).exists())
        && Command::new("node").arg("--version").output().is_ok();
    if !have {
        assert!(
            std::env::var_os("DRAWLOOM_REQUIRE_NODE_TOOLS").is_none(),
            "{what} is required here: Node.js, `npm ci` in tests/gltf{}{}",
            if chromium { ", Chromium" } else { "" },
            if extra.is_empty() {
                String::new()
            } else {
                format!(", {}", extra.join(", "))
            }
        );
        eprintln!("skipping {what}: its tools are not all here");
    }
    have
}
