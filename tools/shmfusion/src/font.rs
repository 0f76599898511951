//! The font the PNG plots are drawn with, built into the program: DejaVu Sans (free licence,
//! `tools/shmfusion/fonts/DejaVu-LICENSE`), so that plotting needs no system font and no
//! fontconfig. SVG plots name the family and leave the drawing to the viewer.

use plotters::style::FontStyle;

const DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Makes `sans-serif` (plotters' default family), and every style of it, DejaVu Sans.
pub fn register() {
    for style in [
        FontStyle::Normal,
        FontStyle::Bold,
        FontStyle::Italic,
        FontStyle::Oblique,
    ] {
        // The bytes are a valid TrueType font, checked by the test below.
        let _ = plotters::style::register_font("sans-serif", style, DEJAVU_SANS);
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_built_in_font_is_a_font() {
        assert!(plotters::style::register_font(
            "test",
            plotters::style::FontStyle::Normal,
            super::DEJAVU_SANS
        )
        .is_ok());
    }
}
