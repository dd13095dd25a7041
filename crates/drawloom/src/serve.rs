//! `drawloom serve`: the web viewer (`web/`, built by `web/build.sh`) on localhost.
//!
//! A small static server, on `127.0.0.1` only: it serves the files under the page's folder,
//! never outside it (no `..`, no absolute paths, no symlinks out), and the draft given on the
//! command line at `/initial.wif`, which the page opens first. One thread a connection; each
//! request is read to at most 8 KiB of headers, and only `GET` and `HEAD` are answered.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};

/// The page's folder: `--root`, else the repository's `web/` this binary was built from.
pub fn root(given: Option<&Path>) -> Result<PathBuf> {
    let dir = given.map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("../../web"),
        Path::to_path_buf,
    );
    if !dir.join("index.html").is_file() {
        bail!(
            "{}: no index.html here; give --root with the web viewer's folder",
            dir.display()
        );
    }
    if !dir.join("pkg/drawloom_web_bg.wasm").is_file() {
        bail!(
            "{}: the page's WebAssembly is not built; run `bash web/build.sh` first",
            dir.display()
        );
    }
    dir.canonicalize()
        .with_context(|| format!("{}: cannot resolve", dir.display()))
}

fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()) {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript",
        Some("wasm") => "application/wasm",
        Some("css") => "text/css",
        Some("svg") => "image/svg+xml",
        Some("png") => "image/png",
        Some("json") => "application/json",
        Some("glsl") => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

/// The file under `root` that `url` names, if it stays there.
fn resolve(root: &Path, url: &str) -> Option<PathBuf> {
    let path = url.split(['?', '#']).next().unwrap_or("/");
    let rel = path.trim_start_matches('/');
    let rel = if rel.is_empty() { "index.html" } else { rel };
    let rel = Path::new(rel);
    if rel.components().any(|c| !matches!(c, Component::Normal(_))) {
        return None;
    }
    let full = root.join(rel).canonicalize().ok()?;
    (full.starts_with(root) && full.is_file()).then_some(full)
}

fn respond(
    stream: &mut TcpStream,
    status: &str,
    kind: &str,
    body: &[u8],
    head: bool,
) -> std::io::Result<()> {
    write!(
        stream,
        "HTTP/1.1 {status}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    if !head {
        stream.write_all(body)?;
    }
    stream.flush()
}

fn handle(mut stream: TcpStream, root: &Path, initial: Option<&[u8]>) -> std::io::Result<()> {
    let mut reader = BufReader::new(stream.try_clone()?.take(8192));
    let mut line = String::new();
    reader.read_line(&mut line)?;
    // The headers are read and dropped.
    let mut header = String::new();
    while reader.read_line(&mut header)? > 2 {
        header.clear();
    }
    let mut parts = line.split_whitespace();
    let (method, url) = (parts.next().unwrap_or(""), parts.next().unwrap_or("/"));
    let head = method == "HEAD";
    if method != "GET" && !head {
        return respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"GET or HEAD\n",
            false,
        );
    }
    if url.split('?').next() == Some("/initial.wif") {
        return match initial {
            Some(bytes) => respond(
                &mut stream,
                "200 OK",
                "text/plain; charset=windows-1252",
                bytes,
                head,
            ),
            None => respond(
                &mut stream,
                "404 Not Found",
                "text/plain",
                b"no draft given\n",
                head,
            ),
        };
    }
    match resolve(root, url).and_then(|p| std::fs::read(&p).ok().map(|b| (p, b))) {
        Some((path, body)) => respond(&mut stream, "200 OK", content_type(&path), &body, head),
        None => respond(
            &mut stream,
            "404 Not Found",
            "text/plain",
            b"not found\n",
            head,
        ),
    }
}

/// Serve `root` (and `initial` at `/initial.wif`) on `127.0.0.1:port` until killed.
pub fn serve(root: PathBuf, port: u16, initial: Option<Vec<u8>>) -> Result<()> {
    let listener = TcpListener::bind(("127.0.0.1", port))
        .with_context(|| format!("cannot listen on 127.0.0.1:{port}"))?;
    let addr = listener.local_addr()?;
    println!("drawloom's viewer at http://{addr}/ (Ctrl-C stops it)");
    std::io::stdout().flush()?;
    let root = Arc::new(root);
    let initial = Arc::new(initial);
    for stream in listener.incoming() {
        let Ok(stream) = stream else { continue };
        let (root, initial) = (Arc::clone(&root), Arc::clone(&initial));
        std::thread::spawn(move || {
            let _ = handle(stream, &root, initial.as_deref());
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_stay_in_the_root() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("src")
            .canonicalize()
            .unwrap();
        assert!(resolve(&root, "/main.rs").is_some());
        assert!(resolve(&root, "/main.rs?x=1").is_some());
        for bad in [
            "/../Cargo.toml",
            "/%2e%2e/Cargo.toml",
            "//etc/passwd",
            "/nothing.js",
            "/./main.rs/..",
        ] {
            assert!(resolve(&root, bad).is_none(), "{bad}");
        }
    }
}
