//! Checks that a plot file is a real picture: a decodable PNG with text where the title and
//! the axis labels are, an SVG with its `<text>` elements.

use std::fs;
use std::path::Path;

/// A decoded PNG as RGB rows.
pub struct Image {
    pub width: usize,
    pub height: usize,
    rgb: Vec<u8>,
}

impl Image {
    pub fn open(path: &Path) -> Image {
        let file = fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
        decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
        let mut reader = decoder.read_info().expect("a valid PNG header");
        let mut buf = vec![0; reader.output_buffer_size().expect("a sane size")];
        let info = reader.next_frame(&mut buf).expect("valid PNG data");
        let channels = info.color_type.samples();
        assert!(
            channels >= 3,
            "colour PNG expected, got {:?}",
            info.color_type
        );
        let (width, height) = (info.width as usize, info.height as usize);
        let mut rgb = Vec::with_capacity(width * height * 3);
        for y in 0..height {
            let row = &buf[y * info.line_size..][..width * channels];
            for px in row.chunks(channels) {
                rgb.extend_from_slice(&px[..3]);
            }
        }
        Image { width, height, rgb }
    }

    /// Pixels darker than light grey in the rectangle `[x0, x1) × [y0, y1)`.
    pub fn dark(&self, x0: usize, x1: usize, y0: usize, y1: usize) -> usize {
        let mut n = 0;
        for y in y0..y1.min(self.height) {
            for x in x0..x1.min(self.width) {
                let p = &self.rgb[(y * self.width + x) * 3..][..3];
                if p.iter().map(|&c| u32::from(c)).sum::<u32>() < 3 * 150 {
                    n += 1;
                }
            }
        }
        n
    }
}

/// The PNG decodes, is not blank, and has ink where the title, the y tick labels and the
/// x axis description are: text is rendered (the font is embedded).
pub fn check_png(path: &Path) {
    let img = Image::open(path);
    assert!(
        img.width >= 800 && img.height >= 500,
        "{}: {}×{}",
        path.display(),
        img.width,
        img.height
    );
    let (w, h) = (img.width, img.height);
    let title = img.dark(w / 4, 3 * w / 4, 0, 60);
    let left = img.dark(0, 100, 60, h - 100);
    let bottom = img.dark(100, w, h - 70, h);
    assert!(
        title > 200,
        "{}: title band has {title} dark pixels",
        path.display()
    );
    assert!(
        left > 200,
        "{}: y labels have {left} dark pixels",
        path.display()
    );
    assert!(
        bottom > 200,
        "{}: x label has {bottom} dark pixels",
        path.display()
    );
    let all = img.dark(0, w, 0, h);
    assert!(all < w * h / 2, "{}: mostly dark?", path.display());
}

/// The SVG parses as XML with an `<svg>` root whose `<text>` elements include `needles`.
pub fn check_svg(path: &Path, needles: &[&str]) {
    let text = fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{}: not XML: {e}", path.display()));
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or("").trim().to_string())
        .collect();
    assert!(
        texts.len() > 10,
        "{}: only {} texts",
        path.display(),
        texts.len()
    );
    for n in needles {
        assert!(
            texts.iter().any(|t| t.contains(n)),
            "{}: no <text> with {n:?} in {texts:?}",
            path.display()
        );
    }
}
