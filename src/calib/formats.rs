//! Vendor frame formats, both ways, all from the same M (docs/calibration-math.md, "Vendor formats").
//!
//! | vendor | translation | orientation |
//! |---|---|---|
//! | UR `p[...]` | metres | rotation vector (radians), angle in [0, π] |
//! | ABB `wobjdata.uframe` | mm | quaternion q1..q4 = w, x, y, z, q1 ≥ 0 |
//! | KUKA `BASE_DATA` | mm | A, B, C (deg), R = Rz(A)·Ry(B)·Rx(C), B in [−90°, 90°] |
//! | FANUC UFRAME | mm | W, P, R (deg), R = Rz(R)·Ry(P)·Rx(W), P in [−90°, 90°] |
//! | ROS `geometry_msgs/Transform` | metres | quaternion x, y, z, w, w ≥ 0 |

use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::{CalibError, Frame, point::check_number};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "lowercase")]
pub enum Vendor {
    Ur,
    Abb,
    Kuka,
    Fanuc,
    Ros,
}

impl Vendor {
    pub const ALL: [Vendor; 5] = [
        Vendor::Ur,
        Vendor::Abb,
        Vendor::Kuka,
        Vendor::Fanuc,
        Vendor::Ros,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Vendor::Ur => "ur",
            Vendor::Abb => "abb",
            Vendor::Kuka => "kuka",
            Vendor::Fanuc => "fanuc",
            Vendor::Ros => "ros",
        }
    }

    /// The values of a pose, in order, with units.
    pub fn fields(self) -> &'static [&'static str] {
        match self {
            Vendor::Ur => &[
                "x (m)", "y (m)", "z (m)", "rx (rad)", "ry (rad)", "rz (rad)",
            ],
            Vendor::Abb => &[
                "x (mm)", "y (mm)", "z (mm)", "q1 (w)", "q2 (x)", "q3 (y)", "q4 (z)",
            ],
            Vendor::Kuka => &["X (mm)", "Y (mm)", "Z (mm)", "A (°)", "B (°)", "C (°)"],
            Vendor::Fanuc => &["X (mm)", "Y (mm)", "Z (mm)", "W (°)", "P (°)", "R (°)"],
            Vendor::Ros => &["x (m)", "y (m)", "z (m)", "qx", "qy", "qz", "qw"],
        }
    }
}

impl std::str::FromStr for Vendor {
    type Err = CalibError;
    fn from_str(s: &str) -> Result<Self, CalibError> {
        Vendor::ALL
            .into_iter()
            .find(|v| v.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| {
                CalibError::InvalidInput(format!(
                    "unknown format {s:?}; use one of ur, abb, kuka, fanuc, ros"
                ))
            })
    }
}

/// ROS `geometry_msgs/Transform`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct RosTransform {
    pub translation_m: [f64; 3],
    pub rotation_xyzw: [f64; 4],
}

/// Every vendor format of one frame: the `formats` object of the CLI and the API.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Formats {
    pub ur: [f64; 6],
    pub abb: [f64; 7],
    pub kuka: [f64; 6],
    pub fanuc: [f64; 6],
    pub ros: RosTransform,
}

impl Formats {
    pub fn from_frame(frame: &Frame) -> Formats {
        let t = frame.translation;
        let tm = t / 1000.0;
        let q = canonical_quaternion(frame);
        let rv = rotation_vector(&q);
        let (a, b, c) = zyx_euler_deg(&frame.rotation);
        Formats {
            ur: [tm.x, tm.y, tm.z, rv.x, rv.y, rv.z],
            abb: [t.x, t.y, t.z, q.w, q.i, q.j, q.k],
            kuka: [t.x, t.y, t.z, a, b, c],
            fanuc: [t.x, t.y, t.z, c, b, a],
            ros: RosTransform {
                translation_m: [tm.x, tm.y, tm.z],
                rotation_xyzw: [q.i, q.j, q.k, q.w],
            },
        }
    }

    /// One vendor's values, in the order of [`Vendor::fields`].
    pub fn values(&self, vendor: Vendor) -> Vec<f64> {
        match vendor {
            Vendor::Ur => self.ur.to_vec(),
            Vendor::Abb => self.abb.to_vec(),
            Vendor::Kuka => self.kuka.to_vec(),
            Vendor::Fanuc => self.fanuc.to_vec(),
            Vendor::Ros => {
                let mut v = self.ros.translation_m.to_vec();
                v.extend(self.ros.rotation_xyzw);
                v
            }
        }
    }
}

impl Formats {
    /// The pose as the vendor's controller writes it: a URScript pose, a RAPID pose, a KRL
    /// FRAME aggregate, FANUC user frame values, or the ROS arguments x y z qx qy qz qw.
    pub fn vendor_line(&self, vendor: Vendor) -> String {
        match vendor {
            Vendor::Ur => {
                let [x, y, z, rx, ry, rz] = self.ur;
                format!("p[{x:.6}, {y:.6}, {z:.6}, {rx:.6}, {ry:.6}, {rz:.6}]")
            }
            Vendor::Abb => {
                let [x, y, z, q1, q2, q3, q4] = self.abb;
                format!("[[{x:.3},{y:.3},{z:.3}],[{q1:.8},{q2:.8},{q3:.8},{q4:.8}]]")
            }
            Vendor::Kuka => {
                let [x, y, z, a, b, c] = self.kuka;
                format!("{{X {x:.3},Y {y:.3},Z {z:.3},A {a:.4},B {b:.4},C {c:.4}}}")
            }
            Vendor::Fanuc => {
                let [x, y, z, w, p, r] = self.fanuc;
                format!("X {x:.3}  Y {y:.3}  Z {z:.3}  W {w:.4}  P {p:.4}  R {r:.4}")
            }
            Vendor::Ros => {
                let [x, y, z] = self.ros.translation_m;
                let [qx, qy, qz, qw] = self.ros.rotation_xyzw;
                format!("{x:.6} {y:.6} {z:.6} {qx:.9} {qy:.9} {qz:.9} {qw:.9}")
            }
        }
    }
}

/// Reads a vendor pose (values in the order of [`Vendor::fields`]) into a frame.
pub fn frame_from_vendor(vendor: Vendor, pose: &[f64]) -> Result<Frame, CalibError> {
    let fields = vendor.fields();
    if pose.len() != fields.len() {
        return Err(CalibError::InvalidPose {
            vendor: vendor.name(),
            why: format!(
                "expected {} values ({}), got {}",
                fields.len(),
                fields.join(", "),
                pose.len()
            ),
        });
    }
    for (name, v) in fields.iter().zip(pose) {
        check_number(&format!("{} {name}", vendor.name()), *v)?;
    }
    let p = |i: usize| pose[i];
    let (translation_mm, rotation) = match vendor {
        Vendor::Ur => (
            Vector3::new(p(0), p(1), p(2)) * 1000.0,
            Rotation3::from_scaled_axis(Vector3::new(p(3), p(4), p(5))).into_inner(),
        ),
        Vendor::Abb => (
            Vector3::new(p(0), p(1), p(2)),
            unit_quaternion(vendor, p(3), p(4), p(5), p(6))?,
        ),
        Vendor::Kuka => (
            Vector3::new(p(0), p(1), p(2)),
            zyx_rotation(p(3), p(4), p(5)),
        ),
        Vendor::Fanuc => (
            Vector3::new(p(0), p(1), p(2)),
            zyx_rotation(p(5), p(4), p(3)),
        ),
        Vendor::Ros => (
            Vector3::new(p(0), p(1), p(2)) * 1000.0,
            unit_quaternion(vendor, p(6), p(3), p(4), p(5))?,
        ),
    };
    Frame::new(rotation, translation_mm)
}

/// Quaternions must be unit length to within typical printing precision.
const QUATERNION_NORM_TOLERANCE: f64 = 1e-3;

fn unit_quaternion(
    vendor: Vendor,
    w: f64,
    x: f64,
    y: f64,
    z: f64,
) -> Result<Matrix3<f64>, CalibError> {
    let q = Quaternion::new(w, x, y, z);
    let norm = q.norm();
    if (norm - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(CalibError::InvalidPose {
            vendor: vendor.name(),
            why: format!(
                "the quaternion has length {norm:.4}; it must be a unit quaternion (length 1)"
            ),
        });
    }
    Ok(UnitQuaternion::from_quaternion(q)
        .to_rotation_matrix()
        .into_inner())
}

/// The frame's rotation as a unit quaternion with w ≥ 0 (at w = 0, the first non-zero of
/// x, y, z positive), so each rotation has one printed form.
fn canonical_quaternion(frame: &Frame) -> Quaternion<f64> {
    let q =
        *UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(frame.rotation))
            .quaternion();
    let first_nonzero = [q.w, q.i, q.j, q.k]
        .into_iter()
        .find(|v| v.abs() > 1e-15)
        .unwrap_or(1.0);
    if first_nonzero < 0.0 { -q } else { q }
}

/// Axis × angle with the angle in [0, π], from a canonical quaternion; robust near 0 and π.
fn rotation_vector(q: &Quaternion<f64>) -> Vector3<f64> {
    let v = Vector3::new(q.i, q.j, q.k);
    let s = v.norm();
    if s < 1e-300 {
        return Vector3::zeros();
    }
    let angle = 2.0 * s.atan2(q.w);
    v * (angle / s)
}

/// R = Rz(a)·Ry(b)·Rx(c), angles in degrees.
fn zyx_rotation(a_deg: f64, b_deg: f64, c_deg: f64) -> Matrix3<f64> {
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), a_deg.to_radians());
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), b_deg.to_radians());
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), c_deg.to_radians());
    (rz * ry * rx).into_inner()
}

/// (a, b, c) in degrees with R = Rz(a)·Ry(b)·Rx(c), b in [−90°, 90°].
///
/// a comes from the first column; then Rz(−a)·R = Ry(b)·Rx(c) gives b and c from entries that
/// stay well conditioned, so the result converts back to the same R even at b = ±90°, where
/// only a − c (or a + c) is determined and any valid split is returned.
fn zyx_euler_deg(r: &Matrix3<f64>) -> (f64, f64, f64) {
    let a = r[(1, 0)].atan2(r[(0, 0)]);
    let m = Rotation3::from_axis_angle(&Vector3::z_axis(), -a).into_inner() * r;
    let b = (-m[(2, 0)]).atan2(m[(0, 0)]);
    let c = (-m[(1, 2)]).atan2(m[(1, 1)]);
    (a.to_degrees(), b.to_degrees(), c.to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(a: f64, b: f64, c: f64) -> Frame {
        Frame::new(zyx_rotation(a, b, c), Vector3::new(450.0, -150.25, 20.5)).unwrap()
    }

    #[test]
    fn kuka_and_fanuc_angles_by_hand() {
        let f = frame(30.0, -20.0, 10.0);
        let formats = Formats::from_frame(&f);
        let [x, y, z, a, b, c] = formats.kuka;
        assert_eq!([x, y, z], [450.0, -150.25, 20.5]);
        assert!((a - 30.0).abs() < 1e-12 && (b + 20.0).abs() < 1e-12 && (c - 10.0).abs() < 1e-12);
        let [_, _, _, w, p, r] = formats.fanuc;
        assert!((w - 10.0).abs() < 1e-12 && (p + 20.0).abs() < 1e-12 && (r - 30.0).abs() < 1e-12);
    }

    #[test]
    fn quarter_turn_about_z_in_every_format() {
        let f = frame(90.0, 0.0, 0.0);
        let fm = Formats::from_frame(&f);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
        assert!(close(
            &fm.ur,
            &[
                0.45,
                -0.15025,
                0.0205,
                0.0,
                0.0,
                std::f64::consts::FRAC_PI_2
            ]
        ));
        assert!(close(&fm.abb, &[450.0, -150.25, 20.5, h, 0.0, 0.0, h]));
        assert!(close(&fm.ros.rotation_xyzw, &[0.0, 0.0, h, h]));
        assert!(close(&fm.ros.translation_m, &[0.45, -0.15025, 0.0205]));
    }

    #[test]
    fn wrong_value_count_and_bad_quaternions_are_explained() {
        let err = frame_from_vendor(Vendor::Kuka, &[1.0, 2.0]).unwrap_err();
        assert_eq!(
            err.to_string(),
            "kuka pose: expected 6 values (X (mm), Y (mm), Z (mm), A (°), B (°), C (°)), got 2"
        );
        let err = frame_from_vendor(Vendor::Abb, &[0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0]).unwrap_err();
        assert!(err.to_string().contains("length 0.5000"), "{err}");
        let err =
            frame_from_vendor(Vendor::Ur, &[0.0, 0.0, f64::INFINITY, 0.0, 0.0, 0.0]).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("ur z (m) is not a finite number (inf)"),
            "{err}"
        );
    }

    #[test]
    fn gimbal_lock_and_half_turns_round_trip() {
        for (a, b, c) in [
            (10.0, 90.0, 20.0),
            (-35.0, -90.0, 5.0),
            (180.0, 0.0, 0.0),
            (0.0, 180.0, 0.0),
            (0.0, 0.0, 180.0),
            (90.0, 0.0, 180.0),
        ] {
            let f = frame(a, b, c);
            let formats = Formats::from_frame(&f);
            for vendor in Vendor::ALL {
                let back = frame_from_vendor(vendor, &formats.values(vendor)).unwrap();
                let err = (back.rotation - f.rotation).amax();
                assert!(err < 1e-9, "{vendor:?} at ({a}, {b}, {c}): {err:e}");
                assert!((back.translation - f.translation).amax() < 1e-9);
            }
        }
    }
}
