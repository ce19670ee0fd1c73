//! A bump of the simulated table: a shift along and turns about the table's own (user) axes,
//! so checks, "calibration due", drift and re-teaching can be practised without a robot.

use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};

/// Largest shift per axis, mm: a bumped cart, not a new station.
pub const MAX_BUMP_MM: f64 = 50.0;
/// Largest turn about each axis, degrees.
pub const MAX_BUMP_DEG: f64 = 10.0;

/// How the table moves: first turned about the user origin (Rz · Ry · Rx, degrees), then
/// shifted by (dx, dy, dz) mm along the user axes it had before the bump.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SimBump {
    /// Shift along user X, mm.
    #[serde(default)]
    pub dx_mm: f64,
    /// Shift along user Y, mm.
    #[serde(default)]
    pub dy_mm: f64,
    /// Shift along user Z, mm.
    #[serde(default)]
    pub dz_mm: f64,
    /// Turn about user Z, degrees.
    #[serde(default)]
    pub rz_deg: f64,
    /// Turn about user X, degrees.
    #[serde(default)]
    pub rx_deg: f64,
    /// Turn about user Y, degrees.
    #[serde(default)]
    pub ry_deg: f64,
}

impl SimBump {
    /// What is wrong with the bump, in words a supervisor can act on.
    pub fn problem(&self) -> Option<String> {
        let shifts = [("dx", self.dx_mm), ("dy", self.dy_mm), ("dz", self.dz_mm)];
        let turns = [
            ("rz", self.rz_deg),
            ("rx", self.rx_deg),
            ("ry", self.ry_deg),
        ];
        if let Some((name, v)) = shifts
            .iter()
            .find(|(_, v)| !(v.is_finite() && v.abs() <= MAX_BUMP_MM))
        {
            return Some(format!(
                "{name} must be a number of mm between −{MAX_BUMP_MM:.0} and {MAX_BUMP_MM:.0}, \
                 not {v}"
            ));
        }
        if let Some((name, v)) = turns
            .iter()
            .find(|(_, v)| !(v.is_finite() && v.abs() <= MAX_BUMP_DEG))
        {
            return Some(format!(
                "{name} must be a number of degrees between −{MAX_BUMP_DEG:.0} and \
                 {MAX_BUMP_DEG:.0}, not {v}"
            ));
        }
        if shifts.iter().chain(&turns).all(|(_, v)| *v == 0.0) {
            return Some("a bump needs a shift or a turn that is not zero".into());
        }
        None
    }

    /// The turn, about the user axes.
    pub fn rotation(&self) -> Rotation3<f64> {
        Rotation3::from_axis_angle(&Vector3::z_axis(), self.rz_deg.to_radians())
            * Rotation3::from_axis_angle(&Vector3::y_axis(), self.ry_deg.to_radians())
            * Rotation3::from_axis_angle(&Vector3::x_axis(), self.rx_deg.to_radians())
    }

    pub fn shift_mm(&self) -> Vector3<f64> {
        Vector3::new(self.dx_mm, self.dy_mm, self.dz_mm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bump_is_refused_out_of_range_or_empty() {
        assert!(SimBump::default().problem().is_some());
        let far = SimBump {
            dx_mm: 51.0,
            ..SimBump::default()
        };
        assert!(far.problem().is_some_and(|p| p.contains("dx")));
        let turned = SimBump {
            rz_deg: f64::NAN,
            ..SimBump::default()
        };
        assert!(turned.problem().is_some_and(|p| p.contains("rz")));
        let fine = SimBump {
            dx_mm: 2.0,
            rz_deg: 0.5,
            ..SimBump::default()
        };
        assert_eq!(fine.problem(), None);
    }
}
