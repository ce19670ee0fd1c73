//! What `uframe simulate` reports: the study's Tables 4 and 5 (RP per pose, RP_all, ratio to
//! the reference) plus accuracy against ground truth, as JSON or as a text table.

use std::fmt;

use serde::Serialize;

use super::Layout;
use crate::calib::Method;
use crate::calib::landmark::LandmarkMethod;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StudyReport {
    pub layout: Layout,
    pub cycles: usize,
    pub seed: u64,
    /// Names of the check poses, in the order of every `rp_mm` list.
    pub poses: Vec<String>,
    pub methods: Vec<MethodReport>,
    pub reference: ReferenceReport,
}

/// The robot's own repeatability, commanded to known robot coordinates.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReferenceReport {
    /// 1-D RP per check pose, mm.
    pub rp_mm: Vec<f64>,
    /// RMS of the per-pose RP, mm.
    pub rp_all_mm: f64,
    /// RP along each user axis (the study's Tables 1–3); null without a 3-D sensor.
    pub axes: Option<AxisReport>,
}

/// RP along user x, y and z, from a run measured in 3-D (the study's Tables 1–3).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisReport {
    /// Per axis (x, y, z), the 1-D RP of each check pose along it, mm.
    pub rp_mm: [Vec<f64>; 3],
    /// Per axis, the RMS of those, mm.
    pub rp_all_mm: [f64; 3],
}

/// A procedure of the study: touched markers or seen landmarks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(untagged)]
pub enum StudyMethod {
    Touched(Method),
    Seen(LandmarkMethod),
}

/// One calibration method's figures; all `None` (JSON null) when the method is unavailable.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MethodReport {
    pub method: StudyMethod,
    /// Number of markers taught.
    pub points: usize,
    /// 1-D RP per check pose with the frame re-taught every cycle, mm.
    pub rp_mm: Option<Vec<f64>>,
    pub rp_all_mm: Option<f64>,
    /// RP_all over the reference RP_all: 1.0 is the physical limit.
    pub ratio_to_reference: Option<f64>,
    /// Mean distance between where the tip goes and where it should be on the real table, over
    /// a grid covering the layout, frame taught once, mm.
    pub accuracy_mean_mm: Option<f64>,
    /// Largest such distance, mm.
    pub accuracy_max_mm: Option<f64>,
    /// The ratio the first-order model (`calib::prediction`) expects before any capture.
    pub predicted_ratio: Option<f64>,
    /// The model's ratio with perfect touches (only the arm's own scatter while guided): the
    /// physical floor for this many touches.
    pub floor_ratio: Option<f64>,
    /// RP along each user axis (the study's Tables 1–3); null without a 3-D sensor.
    pub axes: Option<AxisReport>,
    /// Why the method could not be used with this layout.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unavailable: Option<String>,
}

impl MethodReport {
    pub fn unavailable(method: StudyMethod, points: usize, why: String) -> Self {
        Self {
            method,
            points,
            rp_mm: None,
            rp_all_mm: None,
            ratio_to_reference: None,
            accuracy_mean_mm: None,
            accuracy_max_mm: None,
            predicted_ratio: None,
            floor_ratio: None,
            axes: None,
            unavailable: Some(why),
        }
    }

    fn label(&self) -> String {
        match self.method {
            StudyMethod::Touched(Method::ThreePoint) => "three-point".to_string(),
            StudyMethod::Touched(Method::BestFit) => format!("{}-point best fit", self.points),
            StudyMethod::Touched(Method::Affine) => format!("{}-point affine", self.points),
            StudyMethod::Touched(method @ (Method::SingleLandmark | Method::MultiLandmark)) => {
                method.name().to_string()
            }
            StudyMethod::Seen(LandmarkMethod::SingleLandmark) => "single landmark (RPS)".into(),
            StudyMethod::Seen(LandmarkMethod::MultiLandmark) => {
                format!("{} landmarks, one fit", self.points)
            }
        }
    }
}

impl fmt::Display for StudyReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [w, h] = self.layout.size_mm();
        writeln!(
            f,
            "Positioning repeatability RP, \"{}\" layout ({w:.0} × {h:.0} mm), {} cycles, seed {} (mm)",
            self.layout.name(),
            self.cycles,
            self.seed
        )?;
        write!(f, "{:<24}", "Experiment")?;
        for p in &self.poses {
            write!(f, " {:>6}", format!("RP_{}", p.trim_start_matches('P')))?;
        }
        writeln!(
            f,
            " {:>7} {:>6} {:>9} {:>8} {:>9} {:>6}",
            "RP_all", "ratio", "acc mean", "acc max", "predicted", "floor"
        )?;
        for m in &self.methods {
            write!(f, "{:<24}", m.label())?;
            match (
                &m.rp_mm,
                m.rp_all_mm,
                m.ratio_to_reference,
                m.accuracy_mean_mm,
                m.accuracy_max_mm,
            ) {
                (Some(rp), Some(all), Some(ratio), Some(mean), Some(max)) => {
                    for v in rp {
                        write!(f, " {v:>6.2}")?;
                    }
                    let figure =
                        |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.2}"));
                    writeln!(
                        f,
                        " {all:>7.2} {ratio:>6.2} {mean:>9.2} {max:>8.2} {:>9} {:>6}",
                        figure(m.predicted_ratio),
                        figure(m.floor_ratio)
                    )?;
                }
                _ => writeln!(
                    f,
                    " not available: {}",
                    m.unavailable.as_deref().unwrap_or("no figures")
                )?,
            }
        }
        write!(f, "{:<24}", "reference repeatability")?;
        for v in &self.reference.rp_mm {
            write!(f, " {v:>6.2}")?;
        }
        writeln!(f, " {:>7.2} {:>6.2}", self.reference.rp_all_mm, 1.0)?;
        self.fmt_axes(f)?;
        writeln!(
            f,
            "ratio = RP_all / reference RP_all (1.0 is the robot's physical limit); predicted: the \
             ratio the first-order model expects before any capture, floor: the same with perfect \
             touches; accuracy: frame \
             taught once, tip vs the real table over an 11 × 11 grid, against the simulator's truth."
        )
    }
}

impl StudyReport {
    /// The study's Tables 1–3: RP per pose along each user axis, when measured.
    fn fmt_axes(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Some(reference) = &self.reference.axes else {
            return Ok(());
        };
        for (axis, name) in ["x", "y", "z"].iter().enumerate() {
            writeln!(f, "RP along user {name} (3-D sensor), mm")?;
            let rows = self
                .methods
                .iter()
                .filter_map(|m| m.axes.as_ref().map(|a| (m.label(), a)))
                .chain([("reference repeatability".to_string(), reference)]);
            for (label, figures) in rows {
                write!(f, "{label:<24}")?;
                for v in &figures.rp_mm[axis] {
                    write!(f, " {v:>6.2}")?;
                }
                writeln!(f, " {:>7.2}", figures.rp_all_mm[axis])?;
            }
        }
        Ok(())
    }
}
