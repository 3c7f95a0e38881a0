//! `ecm-remodel sheet`: pictures side by side on one PNG, in rows of `--columns`, each under its
//! file's own size (smaller ones centred in their slot), on white.

use std::path::PathBuf;

use anyhow::Context;
use image::{Rgb, RgbImage};

use crate::input::InputError;
use crate::output::write_atomically;

#[derive(Debug, clap::Args)]
pub struct SheetArgs {
    /// The sheet to write (PNG).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Pictures per row, 1 to 16 (default: all in one row).
    #[arg(long)]
    pub columns: Option<usize>,
    /// The pictures (PNG), in order.
    #[arg(required = true)]
    pub pictures: Vec<PathBuf>,
}

/// Gap between pictures, in pixels.
const GAP: u32 = 10;

pub fn run(a: &SheetArgs) -> anyhow::Result<()> {
    let n = a.pictures.len();
    let columns = a.columns.unwrap_or(n);
    if !(1..=16).contains(&columns) {
        return Err(InputError(format!("--columns = {columns} is out of range: 1 to 16")).into());
    }
    if a.out.extension().and_then(|e| e.to_str()) != Some("png") {
        return Err(InputError(format!(
            "--out {} must end in .png: the sheet is a PNG",
            a.out.display()
        ))
        .into());
    }
    let pictures = a
        .pictures
        .iter()
        .map(|p| {
            image::open(p)
                .map(|i| i.to_rgb8())
                .map_err(|e| InputError(format!("cannot read the picture {}: {e}", p.display())))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let (w, h) = pictures
        .iter()
        .fold((0, 0), |(w, h), p| (w.max(p.width()), h.max(p.height())));
    let rows = n.div_ceil(columns) as u32;
    let columns = columns.min(n) as u32;
    let mut sheet = RgbImage::from_pixel(
        columns * w + (columns + 1) * GAP,
        rows * h + (rows + 1) * GAP,
        Rgb([255, 255, 255]),
    );
    for (k, p) in pictures.iter().enumerate() {
        let (col, row) = (k as u32 % columns, k as u32 / columns);
        let x = GAP + col * (w + GAP) + (w - p.width()) / 2;
        let y = GAP + row * (h + GAP) + (h - p.height()) / 2;
        image::imageops::replace(&mut sheet, p, x as i64, y as i64);
    }
    write_atomically(&a.out, |tmp| {
        sheet
            .save_with_format(tmp, image::ImageFormat::Png)
            .with_context(|| format!("cannot write {}", tmp.display()))
    })?;
    eprintln!(
        "{} pictures on a {} × {} sheet: {}",
        n,
        sheet.width(),
        sheet.height(),
        a.out.display()
    );
    Ok(())
}
