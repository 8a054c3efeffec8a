//! The PNG render check of the drawing tests: an SVG rendered with resvg must parse and must
//! not be blank.

/// Render an SVG with resvg; fails on an unparseable file or a blank picture.
pub fn render_non_blank(name: &str, svg: &str) {
    let tree = resvg::usvg::Tree::from_str(svg, &resvg::usvg::Options::default())
        .unwrap_or_else(|e| panic!("{name}: not a parseable SVG: {e}"));
    let size = tree.size().to_int_size();
    assert!(
        size.width() > 0 && size.height() > 0,
        "{name}: empty picture"
    );
    let mut pix = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).expect("pixmap");
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pix.as_mut(),
    );
    let dark = pix
        .pixels()
        .iter()
        .filter(|p| p.alpha() > 0 && (p.red() as u32 + p.green() as u32 + p.blue() as u32) < 600)
        .count();
    assert!(
        dark > 200,
        "{name}: the rendered picture is blank ({dark} dark pixels)"
    );
}
