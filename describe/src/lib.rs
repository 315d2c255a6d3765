//! The `describe` command of a model crate, its example
//! `describe-<package>`: prints the FMU's `modelDescription.xml`, its
//! documentation page, its picture and the files of its reference
//! experiment, so that the packager (build-fmu) needs no model code linked
//! in, and the FMU's library nothing of this crate (a dev-dependency of the
//! model crate).
//!
//! ```text
//! <describe-example> identifier                    the modelIdentifier
//! <describe-example> xml <generationDateAndTime>   modelDescription.xml (FMI 2.0)
//! <describe-example> xml3 <generationDateAndTime>  modelDescription.xml (FMI 3.0)
//! <describe-example> html                          documentation/index.html
//! <describe-example> png                           model.png (nothing: no picture)
//! <describe-example> reference                     the names of the reference files, one a line
//! <describe-example> reference <name>              one of them
//! ```
//!
//! A model without a page of its own gets [`page::default_page`], generated
//! from its declarations; [`Canvas`] draws the small `model.png` pictures.

use std::io::Write;
use std::process::ExitCode;

pub mod page;

use fmu_runtime::{
    FmuModel, check_declarations, with_fmi3_model_description, with_model_description,
};

/// One file of a reference experiment: its name and what writes it.
pub type ReferenceFile = (&'static str, fn() -> String);

/// What a model documents besides its model description.
pub struct Documentation {
    /// `documentation/index.html`; `None`: [`page::default_page`] of the
    /// declarations.
    pub html: Option<fn() -> String>,
    /// `model.png`; `None`: the FMU has no picture.
    pub png: Option<fn() -> Vec<u8>>,
    /// The files of its reference experiment (FMI-LS-REF and the cross-check
    /// rules): `(name, contents)` with names `ref.csv`, `in.csv`, `ref.opt`,
    /// `ReadMe.md`; empty when the model has none.
    pub reference: &'static [ReferenceFile],
}

impl Documentation {
    /// Nothing but the model description: the generated page, no picture,
    /// no reference experiment.
    pub const GENERATED: Self = Self {
        html: None,
        png: None,
        reference: &[],
    };
}

/// Runs the command for model `M`.
pub fn run<M: FmuModel>(docs: Documentation) -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let bytes = match args.as_slice() {
        [command @ ("xml" | "xml3"), date] => {
            if let Err(e) = check_declarations::<M>() {
                eprintln!(
                    "{}: the declarations break the standard's rules:\n{e}",
                    M::INFO.model_identifier
                );
                return ExitCode::FAILURE;
            }
            match *command {
                "xml" => with_model_description::<M, _>(|md| md.to_xml(date)),
                _ => with_fmi3_model_description::<M, _>(|md| md.to_xml(date)),
            }
            .into_bytes()
        }
        ["identifier"] => format!("{}\n", M::INFO.model_identifier).into_bytes(),
        ["html"] => docs
            .html
            .map_or_else(|| page::default_page::<M>(""), |html| html())
            .into_bytes(),
        ["png"] => docs.png.map(|png| png()).unwrap_or_default(),
        ["reference"] => docs
            .reference
            .iter()
            .map(|(name, _)| format!("{name}\n"))
            .collect::<String>()
            .into_bytes(),
        ["reference", name] => match docs.reference.iter().find(|(n, _)| n == name) {
            Some((_, file)) => file().into_bytes(),
            None => {
                eprintln!("describe: no reference file {name:?}");
                return ExitCode::from(2);
            }
        },
        _ => {
            eprintln!(
                "usage: describe (identifier | xml <generationDateAndTime> | xml3 <generationDateAndTime> | html | png | reference [<name>])"
            );
            return ExitCode::from(2);
        }
    };
    match std::io::stdout().write_all(&bytes) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("describe: {e}");
            ExitCode::FAILURE
        }
    }
}

/// An RGB picture to draw `model.png` with.
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    rgb: Vec<[u8; 3]>,
}

impl Canvas {
    pub fn new(width: usize, height: usize, background: [u8; 3]) -> Self {
        Self {
            width,
            height,
            rgb: vec![background; width * height],
        }
    }

    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if (0..self.width as i64).contains(&x) && (0..self.height as i64).contains(&y) {
            self.rgb[y as usize * self.width + x as usize] = c;
        }
    }

    /// A filled rectangle, corners in pixels.
    pub fn rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: [u8; 3]) {
        for y in y0.round() as i64..y1.round() as i64 {
            for x in x0.round() as i64..x1.round() as i64 {
                self.put(x, y, c);
            }
        }
    }

    /// A filled disc.
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: [u8; 3]) {
        for y in (cy - r).floor() as i64..=(cy + r).ceil() as i64 {
            for x in (cx - r).floor() as i64..=(cx + r).ceil() as i64 {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                if dx * dx + dy * dy <= r * r {
                    self.put(x, y, c);
                }
            }
        }
    }

    /// A line of the given width (a row of discs along it).
    pub fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), width: f64, c: [u8; 3]) {
        let n = ((x1 - x0).hypot(y1 - y0) * 2.0).ceil().max(1.0) as usize;
        for i in 0..=n {
            let s = i as f64 / n as f64;
            self.disc(x0 + s * (x1 - x0), y0 + s * (y1 - y0), width / 2.0, c);
        }
    }

    /// The picture as a PNG file (8-bit RGB).
    pub fn png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let data: Vec<u8> = self.rgb.iter().flatten().copied().collect();
        // Writing into a Vec cannot fail, and the data has the size the
        // header declares.
        encoder
            .write_header()
            .and_then(|mut w| w.write_image_data(&data))
            .expect("PNG encoding into memory");
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What is drawn is what a PNG decoder reads back.
    #[test]
    fn png_decodes_to_the_drawn_pixels() {
        let mut c = Canvas::new(40, 20, [255; 3]);
        c.disc(10.0, 10.0, 3.0, [0, 0, 0]);
        c.rect(30.0, 2.0, 35.0, 5.0, [200, 10, 10]);
        let png = c.png();
        let decoder = png::Decoder::new(std::io::Cursor::new(png));
        let mut reader = decoder.read_info().unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!((info.width, info.height), (40, 20));
        let px = |x: usize, y: usize| &buf[3 * (y * 40 + x)..3 * (y * 40 + x) + 3];
        assert_eq!(px(10, 10), [0, 0, 0]);
        assert_eq!(px(32, 3), [200, 10, 10]);
        assert_eq!(px(20, 15), [255, 255, 255]);
    }
}
