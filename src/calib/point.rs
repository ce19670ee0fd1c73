//! Point pairs (a marker's user coordinates and the robot position captured on it) and the
//! input checks every method shares.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{CalibError, Limits};

/// A marker with its user coordinates and the robot position captured on it, both in mm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub name: String,
    /// Where the layout says the marker is, user frame, mm.
    pub user: Vector3<f64>,
    /// Where the robot's TCP was when touching the marker, robot frame, mm.
    pub robot: Vector3<f64>,
}

impl Point {
    pub fn new(name: impl Into<String>, user: [f64; 3], robot: [f64; 3]) -> Self {
        Self {
            name: name.into(),
            user: Vector3::from(user),
            robot: Vector3::from(robot),
        }
    }
}

/// Largest coordinate magnitude accepted: 100 m. Anything bigger is a unit mistake.
const MAX_COORDINATE_MM: f64 = 100_000.0;

/// Rejects NaN, infinities and absurd magnitudes, naming the point and the axis.
pub fn check_vector(what: &str, v: &Vector3<f64>) -> Result<(), CalibError> {
    if v.iter().all(|c| is_plausible(*c)) {
        return Ok(());
    }
    for (axis, value) in ["x", "y", "z"].iter().zip(v.iter()) {
        check_number(&format!("{what} {axis}"), *value)?;
    }
    Ok(())
}

/// Rejects a non-finite or out-of-range number, naming it.
pub fn check_number(what: &str, value: f64) -> Result<(), CalibError> {
    if !value.is_finite() {
        return Err(CalibError::NotFinite {
            what: what.to_string(),
            value: format!("{value}"),
        });
    }
    if value.abs() > MAX_COORDINATE_MM {
        return Err(CalibError::OutOfRange {
            what: what.to_string(),
            value_mm: value,
            limit_mm: MAX_COORDINATE_MM,
        });
    }
    Ok(())
}

pub(crate) fn is_plausible(value: f64) -> bool {
    value.is_finite() && value.abs() <= MAX_COORDINATE_MM
}

/// The checks every fit starts with: finite numbers, unique names, markers far enough apart
/// (in user and in robot coordinates).
pub fn check_points(points: &[Point], limits: &Limits) -> Result<(), CalibError> {
    for p in points {
        // Names are formatted only on the error path: this runs on every fit.
        if !p
            .user
            .iter()
            .chain(p.robot.iter())
            .all(|c| is_plausible(*c))
        {
            check_vector(&format!("{} user", p.name), &p.user)?;
            check_vector(&format!("{} robot", p.name), &p.robot)?;
        }
    }
    for (i, a) in points.iter().enumerate() {
        for b in &points[i + 1..] {
            if a.name == b.name {
                return Err(CalibError::DuplicateName {
                    name: a.name.clone(),
                });
            }
            check_separation(a, b, "user", (a.user - b.user).norm(), limits)?;
            check_separation(a, b, "robot", (a.robot - b.robot).norm(), limits)?;
        }
    }
    Ok(())
}

fn check_separation(
    a: &Point,
    b: &Point,
    space: &'static str,
    distance_mm: f64,
    limits: &Limits,
) -> Result<(), CalibError> {
    if distance_mm >= limits.min_separation_mm {
        return Ok(());
    }
    let hint = if distance_mm < 1.0 && distance_mm > 0.0 {
        " (values that look like this were often typed in metres)"
    } else if distance_mm == 0.0 && space == "robot" {
        " (was the same marker captured twice?)"
    } else {
        ""
    };
    Err(CalibError::TooClose {
        a: a.name.clone(),
        b: b.name.clone(),
        space,
        distance_mm,
        min_mm: limits.min_separation_mm,
        hint,
    })
}

/// Centroid of a non-empty set of vectors.
pub(crate) fn centroid<'a>(vs: impl ExactSizeIterator<Item = &'a Vector3<f64>>) -> Vector3<f64> {
    let n = vs.len().max(1) as f64;
    vs.fold(Vector3::zeros(), |acc, v| acc + v) / n
}
