//! The simulated wrist camera: it finds the printed landmark nearest its view axis and
//! estimates its pose the way a monocular fiducial detector does. The position within the
//! landmark's plane is good (the grid's corners are sharp); depth comes from the grid's
//! apparent size and tilt from its perspective distortion, both weak, and both worse from
//! farther away and from an oblique view. The estimate is relative to the camera, so whatever
//! the controller gets wrong about the camera's own position (backlash while guided) is in the
//! detection too.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::config::SimConfig;
use super::noise::Noise;
use super::world::LandmarkTruth;
use crate::calib::landmark::DetectedLandmark;

/// What the camera cannot see, in words for the operator.
#[derive(Debug, PartialEq)]
pub enum Unseen {
    NoLandmark,
    OutOfView { id: String, off_axis_deg: f64 },
    OutOfRange { id: String, distance_mm: f64 },
}

impl std::fmt::Display for Unseen {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unseen::NoLandmark => write!(f, "no landmark is on the table"),
            Unseen::OutOfView { id, off_axis_deg } => write!(
                f,
                "landmark {id} is {off_axis_deg:.0}° off the camera's axis, outside its view; \
                 move the camera above it"
            ),
            Unseen::OutOfRange { id, distance_mm } => write!(
                f,
                "landmark {id} is {distance_mm:.0} mm from the camera, out of its focus range; \
                 move the camera to about its standoff above it"
            ),
        }
    }
}

/// One detection by a camera at `camera` (physical, robot frame, looking along robot −z),
/// whose controller believes it is `reported_offset` away from there.
pub fn detect<'a>(
    config: &SimConfig,
    camera: &Vector3<f64>,
    reported_offset: &Vector3<f64>,
    landmarks: impl Iterator<Item = LandmarkTruth<'a>>,
    noise: &mut Noise,
) -> Result<DetectedLandmark, Unseen> {
    let axis = -Vector3::z();
    let nearest = landmarks
        .map(|l| {
            let sight = l.position - camera;
            let off_axis_deg = sight.angle(&axis).to_degrees();
            (l, sight, off_axis_deg)
        })
        .min_by(|a, b| a.2.total_cmp(&b.2));
    let Some((landmark, sight, off_axis_deg)) = nearest else {
        return Err(Unseen::NoLandmark);
    };
    if off_axis_deg > config.camera_half_fov_deg {
        return Err(Unseen::OutOfView {
            id: landmark.id.to_string(),
            off_axis_deg,
        });
    }
    let distance_mm = sight.norm();
    let standoff = config.camera_standoff_mm;
    if !(0.5 * standoff..=3.0 * standoff).contains(&distance_mm) {
        return Err(Unseen::OutOfRange {
            id: landmark.id.to_string(),
            distance_mm,
        });
    }
    let k = distance_mm / standoff;
    // The angle between the line of sight and the landmark's normal.
    let normal = landmark.rotation.column(2).into_owned();
    let oblique = (-sight).angle(&normal).cos().max(0.2);
    let tilt = config.landmark_tilt_sigma_deg.to_radians() * k / oblique;
    let in_plane = config.landmark_position_sigma_mm * k;
    let local_position = noise.normal3(&Vector3::new(
        in_plane,
        in_plane,
        config.landmark_depth_sigma_mm * k * k,
    ));
    let turn = noise.normal3(&Vector3::new(
        tilt,
        tilt,
        config.landmark_yaw_sigma_deg.to_radians(),
    ));
    let error: Matrix3<f64> = *Rotation3::new(turn).matrix();
    Ok(DetectedLandmark {
        id: Some(landmark.id.to_string()),
        position_mm: landmark.position + landmark.rotation * local_position + reported_offset,
        rotation: landmark.rotation * error,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn landmark(at: Vector3<f64>) -> LandmarkTruth<'static> {
        LandmarkTruth {
            id: "L1",
            position: at,
            rotation: Matrix3::identity(),
        }
    }

    /// One detection of a landmark on the table at (500, 0, 0) mm by a camera at `camera`.
    fn look(camera: Vector3<f64>, noise: &mut Noise) -> Result<DetectedLandmark, Unseen> {
        let on_table = Vector3::new(500.0, 0.0, 0.0);
        let config = SimConfig::default();
        detect(
            &config,
            &camera,
            &Vector3::zeros(),
            [landmark(on_table)].into_iter(),
            noise,
        )
    }

    #[test]
    fn the_camera_sees_a_landmark_below_it_and_says_why_not_otherwise() {
        let mut noise = Noise::new(1);
        let above = Vector3::new(500.0, 0.0, 200.0);
        let seen = look(above, &mut noise).unwrap();
        assert!((seen.position_mm - Vector3::new(500.0, 0.0, 0.0)).norm() < 1.5);
        assert!((seen.rotation.transpose() * seen.rotation - Matrix3::identity()).norm() < 1e-9);
        let aside = look(above + Vector3::new(300.0, 0.0, 0.0), &mut noise).unwrap_err();
        assert!(aside.to_string().contains("outside its view"), "{aside}");
        let far = look(Vector3::new(500.0, 0.0, 900.0), &mut noise).unwrap_err();
        assert!(far.to_string().contains("out of its focus range"), "{far}");
        let config = SimConfig::default();
        let none = detect(
            &config,
            &above,
            &Vector3::zeros(),
            [].into_iter(),
            &mut noise,
        );
        assert_eq!(none.unwrap_err(), Unseen::NoLandmark);
    }

    /// Seen square-on from the standoff, the orientation errs by the configured σ, and from
    /// twice as far the tilt errs twice as much.
    #[test]
    fn orientation_errors_follow_the_settings_and_grow_with_distance() {
        let config = SimConfig::default();
        let mut noise = Noise::new(7);
        let n = 400;
        let (mut tilt2, mut yaw2) = (0.0, 0.0);
        for _ in 0..n {
            let seen = look(Vector3::new(500.0, 0.0, 200.0), &mut noise).unwrap();
            let r = Rotation3::from_matrix_unchecked(seen.rotation).scaled_axis();
            tilt2 += r.x * r.x;
            yaw2 += r.z * r.z;
        }
        let tilt = (tilt2 / f64::from(n)).sqrt().to_degrees();
        let yaw = (yaw2 / f64::from(n)).sqrt().to_degrees();
        let near = |value: f64, sigma: f64| (value / sigma - 1.0).abs() < 0.15;
        assert!(near(tilt, config.landmark_tilt_sigma_deg), "tilt σ {tilt}°");
        assert!(near(yaw, config.landmark_yaw_sigma_deg), "yaw σ {yaw}°");
        let mut far2 = 0.0;
        for _ in 0..n {
            let seen = look(Vector3::new(500.0, 0.0, 400.0), &mut noise).unwrap();
            far2 += Rotation3::from_matrix_unchecked(seen.rotation)
                .scaled_axis()
                .x
                .powi(2);
        }
        let far = (far2 / f64::from(n)).sqrt().to_degrees();
        assert!(
            near(far, 2.0 * config.landmark_tilt_sigma_deg),
            "tilt σ {far}° from 400 mm"
        );
    }
}
