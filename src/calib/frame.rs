//! The user frame M: p_robot = R · p_user + t (docs/calibration-math.md), and the difference of two frames.

use nalgebra::{Matrix3, Matrix4, Vector3};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::CalibError;

/// A rigid user frame: `rotation` is proper (orthonormal, det +1); its columns are the user
/// axes in robot coordinates and `translation` is the user origin in robot coordinates, mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

/// How far one frame is from another: what drift and "moved since last time" report.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, utoipa::ToSchema)]
pub struct FrameDelta {
    /// Distance between the two origins, mm.
    pub translation_mm: f64,
    /// Angle of the rotation that takes one frame's axes to the other's, degrees.
    pub rotation_deg: f64,
}

/// Tolerance for accepting a matrix as a rotation (‖RᵀR − I‖ and |det − 1|).
const ROTATION_TOLERANCE: f64 = 1e-6;

impl Frame {
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// Builds a frame, checking that `rotation` is a proper rotation.
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Result<Self, CalibError> {
        if rotation
            .iter()
            .chain(translation.iter())
            .any(|v| !v.is_finite())
        {
            return Err(CalibError::InvalidFrame {
                why: "it contains a value that is not a finite number".into(),
            });
        }
        let orthonormality = (rotation.transpose() * rotation - Matrix3::identity()).norm();
        if orthonormality > ROTATION_TOLERANCE {
            return Err(CalibError::InvalidFrame {
                why: format!("its 3×3 part is not a rotation (‖RᵀR − I‖ = {orthonormality:.2e})"),
            });
        }
        if rotation.determinant() < 0.0 {
            return Err(CalibError::InvalidFrame {
                why: "its 3×3 part is a reflection (det = −1): the frame is left-handed".into(),
            });
        }
        Ok(Self {
            rotation,
            translation,
        })
    }

    /// Builds a frame from a 4×4 homogeneous matrix (last row 0 0 0 1).
    pub fn from_matrix(m: &Matrix4<f64>) -> Result<Self, CalibError> {
        let last = m.row(3);
        if (last[0].abs() + last[1].abs() + last[2].abs() + (last[3] - 1.0).abs()) > 1e-9 {
            return Err(CalibError::InvalidFrame {
                why: "the last row of the 4×4 matrix must be 0 0 0 1".into(),
            });
        }
        Self::new(
            m.fixed_view::<3, 3>(0, 0).into_owned(),
            m.fixed_view::<3, 1>(0, 3).into_owned(),
        )
    }

    /// The 4×4 homogeneous matrix M with P_robot = M · P_user.
    pub fn matrix(&self) -> Matrix4<f64> {
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        m
    }

    /// The matrix as rows, the shape every JSON document uses.
    pub fn rows(&self) -> [[f64; 4]; 4] {
        let m = self.matrix();
        std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
    }

    pub fn to_robot(&self, user: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * user + self.translation
    }

    pub fn to_user(&self, robot: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.transpose() * (robot - self.translation)
    }

    /// The difference from `self` to `other`: origin distance and rotation angle.
    pub fn difference(&self, other: &Frame) -> FrameDelta {
        FrameDelta {
            translation_mm: (other.translation - self.translation).norm(),
            rotation_deg: angle_between_deg(&self.rotation, &other.rotation),
        }
    }
}

/// The angle of the rotation that takes `a` to `b`, degrees. Clamped: for nearly equal
/// rotations rounding can put the cosine a hair above 1, where `acos` (and nalgebra's
/// `Rotation3::angle`) gives NaN.
pub(crate) fn angle_between_deg(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    let cos = (((a.transpose() * b).trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
    cos.acos().to_degrees()
}

/// JSON shape: `{"matrix": [[4 × 4, row-major]]}`.
#[derive(Serialize, Deserialize, utoipa::ToSchema)]
#[schema(as = Frame)]
struct FrameJson {
    /// M with P_robot = M · P_user, row-major, mm.
    matrix: [[f64; 4]; 4],
}

/// The OpenAPI schema is that of the JSON shape.
impl utoipa::PartialSchema for Frame {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        <FrameJson as utoipa::PartialSchema>::schema()
    }
}

impl utoipa::ToSchema for Frame {
    fn name() -> std::borrow::Cow<'static, str> {
        "Frame".into()
    }
}

impl Serialize for Frame {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        FrameJson {
            matrix: self.rows(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for Frame {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let json = FrameJson::deserialize(d)?;
        let m = Matrix4::from_fn(|r, c| json.matrix[r][c]);
        Frame::from_matrix(&m).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    #[test]
    fn difference_of_a_shifted_and_turned_frame() {
        let a = Frame::identity();
        let b = Frame::new(
            Rotation3::from_axis_angle(&Vector3::z_axis(), 2f64.to_radians()).into_inner(),
            Vector3::new(3.0, 4.0, 0.0),
        )
        .unwrap();
        let d = a.difference(&b);
        assert!((d.translation_mm - 5.0).abs() < 1e-12);
        assert!((d.rotation_deg - 2.0).abs() < 1e-9);
    }

    #[test]
    fn reflections_and_shears_are_not_frames() {
        let mirror = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let err = Frame::new(mirror, Vector3::zeros()).unwrap_err();
        assert!(err.to_string().contains("left-handed"), "{err}");
        let mut shear = Matrix3::identity();
        shear[(0, 1)] = 0.01;
        assert_eq!(
            Frame::new(shear, Vector3::zeros()).unwrap_err().code(),
            "invalid_frame"
        );
    }

    #[test]
    fn user_and_robot_coordinates_round_trip() {
        let f = Frame::new(
            Rotation3::from_euler_angles(0.1, -0.2, 0.3).into_inner(),
            Vector3::new(400.0, -100.0, 20.0),
        )
        .unwrap();
        let u = Vector3::new(12.0, 34.0, 5.0);
        assert!((f.to_user(&f.to_robot(&u)) - u).norm() < 1e-12);
    }

    #[test]
    fn json_is_the_row_major_matrix() {
        let f = Frame::new(Matrix3::identity(), Vector3::new(1.0, 2.0, 3.0)).unwrap();
        let json = serde_json::to_value(f).unwrap();
        assert_eq!(json["matrix"][0], serde_json::json!([1.0, 0.0, 0.0, 1.0]));
        assert_eq!(json["matrix"][2][3], 3.0);
        let back: Frame = serde_json::from_value(json).unwrap();
        assert_eq!(back, f);
    }
}
