//! A frame version's surface correction as files, next to the vendors' rigid frame
//! ([`super::files`]): a grid (JSON and CSV: user x, y in mm → height correction in mm, the
//! step stated) and a URScript function a UR program can call. Without a correction each file
//! says that none was chosen and why. Comments are plain ASCII, as in the vendor files.

use serde::Serialize;

use super::files::{FrameFile, identifier};
use crate::calib::surface::SurfaceCorrection;
use crate::store::FrameVersion;

/// Grid step of the exported correction, mm: a bow of a few tenths of a millimetre over a
/// table changes by micrometres within it.
pub const GRID_STEP_MM: f64 = 10.0;

const CONVENTION: &str = "P_robot = M * (x, y, z + dz(x, y)): M the rigid frame of this version, \
     x, y, z user coordinates in mm, dz the height correction in mm along user z";

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceFileKind {
    Json,
    Csv,
    UrScript,
}

impl SurfaceFileKind {
    pub const ALL: [SurfaceFileKind; 3] = [
        SurfaceFileKind::Json,
        SurfaceFileKind::Csv,
        SurfaceFileKind::UrScript,
    ];

    /// The last segment of the download URL, which is also the file's suffix.
    pub fn name(self) -> &'static str {
        match self {
            SurfaceFileKind::Json => "surface.json",
            SurfaceFileKind::Csv => "surface.csv",
            SurfaceFileKind::UrScript => "surface.script",
        }
    }

    pub fn title(self) -> &'static str {
        match self {
            SurfaceFileKind::Json => "Surface correction grid (JSON)",
            SurfaceFileKind::Csv => "Surface correction grid (CSV)",
            SurfaceFileKind::UrScript => "Surface correction (URScript function)",
        }
    }

    pub fn from_name(name: &str) -> Option<SurfaceFileKind> {
        SurfaceFileKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// The correction sampled every [`GRID_STEP_MM`] over the rectangle it was fitted on: the
/// x and y values (mm) and one row of corrections per y (mm).
pub struct SurfaceGrid {
    pub x_mm: Vec<f64>,
    pub y_mm: Vec<f64>,
    pub dz_mm: Vec<Vec<f64>>,
}

impl SurfaceGrid {
    pub fn of(surface: &SurfaceCorrection) -> Self {
        let axis = |k: usize| -> Vec<f64> {
            let (centre, half) = (surface.centre_mm[k], surface.half_size_mm[k]);
            let steps = (2.0 * half / GRID_STEP_MM).ceil().max(0.0) as usize;
            (0..=steps)
                .map(|i| (centre - half + i as f64 * GRID_STEP_MM).min(centre + half))
                .collect()
        };
        let (x_mm, y_mm) = (axis(0), axis(1));
        let dz_mm = y_mm
            .iter()
            .map(|&y| x_mm.iter().map(|&x| surface.height_mm(x, y)).collect())
            .collect();
        Self { x_mm, y_mm, dz_mm }
    }
}

/// The correction as a document: the grid (mm) and the quadratic, or why there is none. The
/// JSON file and `GET /api/v1/frames/{id}/surface`.
#[derive(Clone, Debug, Serialize, utoipa::ToSchema)]
pub struct SurfaceExport {
    pub frame_version_id: i64,
    /// P_robot = M · (x, y, z + dz(x, y)), mm.
    pub convention: &'static str,
    pub units: &'static str,
    pub grid_step_mm: f64,
    /// The grid's user x and y values, mm (empty without a correction).
    pub x_mm: Vec<f64>,
    pub y_mm: Vec<f64>,
    /// One row per y value, one correction per x value, mm.
    pub dz_mm: Vec<Vec<f64>>,
    /// The quadratic itself; null when none was chosen.
    pub surface: Option<SurfaceCorrection>,
    /// Why none was chosen; null with a correction.
    pub why: Option<String>,
}

impl SurfaceExport {
    pub fn new(frame_version_id: i64, surface: Result<&SurfaceCorrection, &str>) -> Self {
        let (grid, surface, why) = match surface {
            Ok(s) => (SurfaceGrid::of(s), Some(s.clone()), None),
            Err(why) => (
                SurfaceGrid {
                    x_mm: Vec::new(),
                    y_mm: Vec::new(),
                    dz_mm: Vec::new(),
                },
                None,
                Some(format!("no surface correction was chosen: {why}")),
            ),
        };
        Self {
            frame_version_id,
            convention: CONVENTION,
            units: "mm",
            grid_step_mm: GRID_STEP_MM,
            x_mm: grid.x_mm,
            y_mm: grid.y_mm,
            dz_mm: grid.dz_mm,
            surface,
            why,
        }
    }
}

/// The file of `kind` for `frame`, with its correction or the reason it has none.
pub fn surface_file(
    kind: SurfaceFileKind,
    frame: &FrameVersion,
    surface: Result<&SurfaceCorrection, &str>,
) -> FrameFile {
    let name = identifier(&frame.frame_name);
    let about = format!(
        "uframe surface correction of user frame {name}, robot {}, version {}",
        identifier(&frame.robot),
        frame.version
    );
    let body = match kind {
        SurfaceFileKind::Json => {
            let mut text = serde_json::to_string_pretty(&SurfaceExport::new(frame.id, surface))
                .unwrap_or_default();
            text.push('\n');
            text
        }
        SurfaceFileKind::Csv => csv(&about, surface),
        SurfaceFileKind::UrScript => urscript(&about, surface),
    };
    FrameFile {
        file_name: format!("{}-v{}-{}", name, frame.version, kind.name()),
        body,
    }
}

fn csv(about: &str, surface: Result<&SurfaceCorrection, &str>) -> String {
    let mut out = format!("# {about}\n# {CONVENTION}\n");
    match surface {
        Ok(s) => {
            out.push_str(&format!("# grid step {GRID_STEP_MM} mm\nx_mm,y_mm,dz_mm\n"));
            let grid = SurfaceGrid::of(s);
            for (y, row) in grid.y_mm.iter().zip(&grid.dz_mm) {
                for (x, dz) in grid.x_mm.iter().zip(row) {
                    out.push_str(&format!("{x:.1},{y:.1},{dz:.4}\n"));
                }
            }
        }
        Err(why) => out.push_str(&format!(
            "# no surface correction was chosen: {}\nx_mm,y_mm,dz_mm\n",
            ascii_line(why)
        )),
    }
    out
}

fn urscript(about: &str, surface: Result<&SurfaceCorrection, &str>) -> String {
    let head = format!(
        "# {about}\n\
         # {CONVENTION}.\n\
         # uframe_surface_dz(x_mm, y_mm): user x and y in mm, returns dz in mm. URScript poses are\n\
         # in metres: p_user = p[x_mm / 1000, y_mm / 1000, (z_mm + uframe_surface_dz(x_mm, y_mm)) / 1000,\n\
         # rx, ry, rz], then pose_trans(user_frame, p_user).\n"
    );
    match surface {
        Ok(s) => {
            let [c0, c1, c2, c3, c4, c5] = s.coefficients_mm;
            let [cx, cy] = s.centre_mm;
            format!(
                "{head}\
                 # dz = c0 + c1 s + c2 t + c3 s^2 + c4 s t + c5 t^2 (mm), s = (x - {cx:.3}) / {scale:.3},\n\
                 # t = (y - {cy:.3}) / {scale:.3}; fitted over x {x0:.1} to {x1:.1} mm, y {y0:.1} to {y1:.1} mm.\n\
                 def uframe_surface_dz(x_mm, y_mm):\n\
                 \x20 local s = (x_mm - {cx:.6}) / {scale:.6}\n\
                 \x20 local t = (y_mm - {cy:.6}) / {scale:.6}\n\
                 \x20 return {c0:.9} + {c1:.9} * s + {c2:.9} * t + {c3:.9} * s * s + {c4:.9} * s * t + {c5:.9} * t * t\n\
                 end\n",
                scale = s.scale_mm,
                x0 = cx - s.half_size_mm[0],
                x1 = cx + s.half_size_mm[0],
                y0 = cy - s.half_size_mm[1],
                y1 = cy + s.half_size_mm[1],
            )
        }
        Err(why) => format!(
            "{head}\
             # No surface correction was chosen: {}.\n\
             # The function returns 0 so a program written for a correction runs unchanged.\n\
             def uframe_surface_dz(x_mm, y_mm):\n\
             \x20 return 0.0\n\
             end\n",
            ascii_line(why)
        ),
    }
}

/// A reason as one plain ASCII comment line (the core's messages hold "×" and "°").
fn ascii_line(text: &str) -> String {
    text.chars()
        .map(|c| match c {
            '\n' | '\r' => ' ',
            c if c.is_ascii() => c,
            _ => '?',
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bowl() -> SurfaceCorrection {
        SurfaceCorrection {
            centre_mm: [300.0, 200.0],
            scale_mm: 300.0,
            half_size_mm: [300.0, 200.0],
            coefficients_mm: [0.1, 0.0, 0.0, -0.2, 0.0, -0.1],
        }
    }

    #[test]
    fn the_grid_covers_the_fitted_rectangle_at_the_stated_step() {
        let grid = SurfaceGrid::of(&bowl());
        assert_eq!(grid.x_mm.len(), 61);
        assert_eq!(grid.y_mm.len(), 41);
        assert_eq!((grid.x_mm[0], grid.x_mm[60]), (0.0, 600.0));
        assert_eq!((grid.y_mm[1] - grid.y_mm[0]), GRID_STEP_MM);
        // At the centre the correction is c0; at a corner c0 + c3 + c5 (s, t = ±1, ±2/3).
        assert!((grid.dz_mm[20][30] - 0.1).abs() < 1e-12);
        let corner = 0.1 - 0.2 - 0.1 * (200.0f64 / 300.0).powi(2);
        assert!((grid.dz_mm[0][0] - corner).abs() < 1e-12);
    }

    #[test]
    fn the_urscript_function_computes_what_the_core_does() {
        // Evaluate the exported expression by hand at one point, as a UR controller would.
        let s = bowl();
        let text = urscript("about", Ok(&s));
        assert!(
            text.contains("def uframe_surface_dz(x_mm, y_mm):"),
            "{text}"
        );
        assert!(text.is_ascii(), "{text}");
        let (x, y) = (120.0, 330.0);
        let (u, v) = ((x - 300.0) / 300.0, (y - 200.0) / 300.0);
        let by_hand = 0.1 - 0.2 * u * u - 0.1 * v * v;
        assert!((by_hand - s.height_mm(x, y)).abs() < 1e-12);
        assert!(text.contains("-0.200000000 * s * s"), "{text}");
    }

    #[test]
    fn without_a_correction_every_file_says_why() {
        let why = "the table is flat enough (0.051 mm × 0.7)";
        let text = urscript("about", Err(why));
        assert!(text.contains("No surface correction was chosen: the table is flat"));
        assert!(text.contains("return 0.0") && text.is_ascii(), "{text}");
        assert!(csv("about", Err(why)).contains("# no surface correction was chosen"));
    }
}
