//! What every figure of the project shares: the font (read at run time, none is shipped) and
//! the colour of each control law. `experiments` (the paper's figures) and `study` (the
//! Monte-Carlo plots) draw with plotters' bitmap backend through this crate, so the same law
//! has the same colour everywhere and neither crate depends on the other.
//!
//! Text is drawn with plotters' `ab_glyph` renderer from a TrueType font: `$EXPERIMENTS_FONT` if
//! set, else the first DejaVu Sans found in the usual system font directories (Debian/Ubuntu:
//! package `fonts-dejavu-core`).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use control::Law;
use plotters::style::{register_font, FontStyle, RGBColor};

/// The font family every plot uses.
pub const FONT: &str = "sans-serif";

/// Where a DejaVu Sans (regular, bold) is looked for, in order.
const FONT_CANDIDATES: &[(&str, &str)] = &[
    (
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/local/share/fonts/DejaVuSans.ttf",
        "/usr/local/share/fonts/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
        "/usr/share/fonts/truetype/liberation/LiberationSans-Bold.ttf",
    ),
];

fn load_font(path: &Path) -> Result<&'static [u8], String> {
    let bytes = std::fs::read(path).map_err(|e| format!("reading font {}: {e}", path.display()))?;
    Ok(Box::leak(bytes.into_boxed_slice()))
}

fn register(bytes: &'static [u8], style: FontStyle, path: &Path) -> Result<(), String> {
    for family in [FONT, "serif", "monospace"] {
        register_font(family, style, bytes)
            .map_err(|_| format!("{} is not a usable TrueType font", path.display()))?;
    }
    Ok(())
}

fn init_fonts_once() -> Result<(), String> {
    let (regular, bold) = match std::env::var_os("EXPERIMENTS_FONT") {
        Some(p) => (PathBuf::from(p), None),
        None => {
            let found = FONT_CANDIDATES
                .iter()
                .find(|(r, _)| Path::new(r).is_file())
                .ok_or_else(|| {
                    format!(
                        "no TrueType font found for the plots (looked for {}). Install DejaVu \
                         (Debian/Ubuntu: `apt-get install fonts-dejavu-core`) or set \
                         EXPERIMENTS_FONT to a .ttf file",
                        FONT_CANDIDATES
                            .iter()
                            .map(|(r, _)| *r)
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                })?;
            (PathBuf::from(found.0), Some(PathBuf::from(found.1)))
        }
    };
    let bytes = load_font(&regular)?;
    register(bytes, FontStyle::Normal, &regular)?;
    let bold_bytes = match bold.filter(|b| b.is_file()) {
        Some(b) => load_font(&b)?,
        None => bytes,
    };
    register(bold_bytes, FontStyle::Bold, &regular)?;
    Ok(())
}

/// Loads and registers the plot font (once per process).
pub fn init_fonts() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(init_fonts_once).clone()
}

/// Line colour of each law, by its position in [`Law::ALL`] (the colour-blind-safe Okabe–Ito
/// palette: blue, vermillion, bluish green, reddish purple, …).
pub fn law_color(law: Law) -> RGBColor {
    const PALETTE: [RGBColor; 7] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(0, 0, 0),
    ];
    let i = Law::ALL.iter().position(|&l| l == law).unwrap_or(0);
    PALETTE[i % PALETTE.len()]
}
