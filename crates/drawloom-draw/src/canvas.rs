//! One drawing, two outputs: the same calls draw into a PNG raster (text in the built-in
//! [`crate::font`]) or into an SVG document (real text, selectable and searchable).
//!
//! Coordinates are whole pixels from the top left; in SVG a pixel is a user unit, so the two
//! outputs agree in layout exactly, and only the glyphs differ.

use crate::Raster as Image;
use crate::font;

/// Where a text's `x` stands along it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// `x` is the text's left end.
    Start,
    /// `x` is its middle.
    Middle,
    /// `x` is its right end.
    End,
}

/// A surface to draw rectangles and labels on.
pub trait Canvas {
    /// Fill `w × h` pixels from `(x, y)`.
    fn rect(&mut self, x: usize, y: usize, w: usize, h: usize, color: [u8; 3]);
    /// One line of `text`, its glyphs' top at `y`, `scale` times the 5 × 7 font's size.
    fn text(&mut self, x: usize, y: usize, text: &str, scale: usize, color: [u8; 3], at: Anchor);
}

fn left_of(x: usize, width: usize, at: Anchor) -> usize {
    match at {
        Anchor::Start => x,
        Anchor::Middle => x.saturating_sub(width / 2),
        Anchor::End => x.saturating_sub(width),
    }
}

impl Canvas for Image {
    fn rect(&mut self, x: usize, y: usize, w: usize, h: usize, color: [u8; 3]) {
        self.fill_rect(x, y, w, h, color);
    }

    fn text(&mut self, x: usize, y: usize, text: &str, scale: usize, color: [u8; 3], at: Anchor) {
        let x = left_of(x, font::width(text, scale), at);
        font::draw(self, x, y, text, scale, color);
    }
}

/// An SVG document being drawn.
pub struct Svg {
    width: usize,
    height: usize,
    body: String,
}

impl Svg {
    /// A blank document of `width × height` pixels filled with `background`.
    pub fn new(width: usize, height: usize, background: [u8; 3]) -> Svg {
        let mut svg = Svg {
            width,
            height,
            body: String::new(),
        };
        svg.rect(0, 0, width, height, background);
        svg
    }

    /// The whole document.
    pub fn finish(self) -> String {
        format!(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
             viewBox=\"0 0 {w} {h}\" shape-rendering=\"crispEdges\">\n{body}</svg>\n",
            w = self.width,
            h = self.height,
            body = self.body
        )
    }
}

fn hex(c: [u8; 3]) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// `text` with XML's five special characters escaped and control characters dropped.
fn escaped(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if c.is_control() => {}
            c => out.push(c),
        }
    }
    out
}

impl Canvas for Svg {
    fn rect(&mut self, x: usize, y: usize, w: usize, h: usize, color: [u8; 3]) {
        use std::fmt::Write;
        if w > 0 && h > 0 {
            let _ = writeln!(
                self.body,
                "<rect x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\" fill=\"{}\"/>",
                hex(color)
            );
        }
    }

    fn text(&mut self, x: usize, y: usize, text: &str, scale: usize, color: [u8; 3], at: Anchor) {
        use std::fmt::Write;
        let anchor = match at {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        };
        // A 9-unit monospace face has capitals about 7 units tall: the raster font's height,
        // so that the SVG's labels sit where the PNG's do.
        let _ = writeln!(
            self.body,
            "<text x=\"{x}\" y=\"{}\" font-family=\"DejaVu Sans Mono, Menlo, Consolas, monospace\" \
             font-size=\"{}\" text-anchor=\"{anchor}\" fill=\"{}\">{}</text>",
            y + font::GLYPH_H * scale,
            9 * scale,
            hex(color),
            escaped(text)
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_escapes_its_text_and_keeps_its_size() {
        let mut svg = Svg::new(30, 20, [255; 3]);
        svg.text(1, 2, "a<b & \"c\"\u{7}", 1, [0; 3], Anchor::Start);
        let doc = svg.finish();
        assert!(doc.contains("a&lt;b &amp; &quot;c&quot;</text>"), "{doc}");
        assert!(doc.contains("width=\"30\" height=\"20\""));
    }

    #[test]
    fn anchors_place_text_by_its_width() {
        let w = font::width("123", 1);
        assert_eq!(left_of(50, w, Anchor::End), 50 - w);
        assert_eq!(left_of(50, w, Anchor::Middle), 50 - w / 2);
        assert_eq!(left_of(3, w, Anchor::End), 0);
    }
}
