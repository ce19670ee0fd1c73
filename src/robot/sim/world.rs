//! The physical world of the simulator: where the user frame truly is, the shape of the table,
//! the markers on it, and how the arm's kinematics err. Everything here is deterministic; the
//! random parts of the simulation live in [`super::noise`].

use nalgebra::{Matrix3, Rotation3, Vector2, Vector3};

use super::bump::SimBump;
use super::config::SimConfig;
use super::noise;

/// A marker block glued on the table (user coordinates of its centre, mm).
#[derive(Clone, Debug, PartialEq)]
struct Marker {
    centre_user: Vector2<f64>,
    /// Height of its top above the nominal marker-top plane (user z = 0), mm: the table's bow
    /// under its centre plus its own height difference.
    top_z: f64,
}

/// A printed landmark lying on the table, on a plate of the markers' height.
#[derive(Clone, Debug, PartialEq)]
struct Landmark {
    id: String,
    centre_user: Vector3<f64>,
    yaw_deg: f64,
}

/// Where a landmark truly is, robot frame: its centre, mm, and its axes (columns x, y, normal).
pub struct LandmarkTruth<'a> {
    pub id: &'a str,
    pub position: Vector3<f64>,
    pub rotation: Matrix3<f64>,
}

/// The hidden truth of the set-up.
#[derive(Clone, Debug)]
pub struct World {
    rotation: Matrix3<f64>,
    translation: Vector3<f64>,
    /// The arm's absolute-accuracy error: reached = kinematics · commanded (about the base).
    kinematics: Matrix3<f64>,
    kinematics_inv: Matrix3<f64>,
    markers: Vec<Marker>,
    landmarks: Vec<Landmark>,
    seed: u64,
    bow_mm: f64,
    table_centre: Vector2<f64>,
    table_half: Vector2<f64>,
    marker_height_sigma_mm: f64,
    marker_block_height_mm: f64,
    marker_half: Vector2<f64>,
    sigma0: f64,
    sweet_spot: Vector2<f64>,
    growth: f64,
}

impl World {
    pub fn new(config: &SimConfig) -> Self {
        let rotation =
            Rotation3::from_axis_angle(&Vector3::z_axis(), config.frame_yaw_deg.to_radians())
                * Rotation3::from_axis_angle(
                    &Vector3::y_axis(),
                    config.frame_tilt_y_deg.to_radians(),
                )
                * Rotation3::from_axis_angle(
                    &Vector3::x_axis(),
                    config.frame_tilt_x_deg.to_radians(),
                );
        let kinematics = Rotation3::from_axis_angle(
            &Vector3::z_axis(),
            config.kinematic_yaw_error_deg.to_radians(),
        )
        .into_inner()
            * (1.0 + config.kinematic_scale_error);
        // A rotation times a positive scale is always invertible; the fallback is never taken.
        let kinematics_inv = kinematics.try_inverse().unwrap_or_else(Matrix3::identity);
        Self {
            rotation: rotation.into_inner(),
            translation: Vector3::from(config.frame_origin_mm),
            kinematics,
            kinematics_inv,
            markers: Vec::new(),
            landmarks: Vec::new(),
            seed: config.seed,
            bow_mm: config.table_bow_mm,
            table_centre: Vector2::from(config.table_centre_user_mm),
            table_half: Vector2::from(config.table_size_mm) / 2.0,
            marker_height_sigma_mm: config.marker_height_sigma_mm,
            marker_block_height_mm: config.marker_block_height_mm,
            marker_half: Vector2::from(config.marker_size_mm) / 2.0,
            sigma0: config.repeatability_sigma_mm,
            sweet_spot: Vector2::from(config.sweet_spot_mm),
            growth: config.repeatability_growth_per_100mm2,
        }
    }

    /// The true user frame: p_robot = rotation · p_user + translation.
    pub fn frame(&self) -> (Matrix3<f64>, Vector3<f64>) {
        (self.rotation, self.translation)
    }

    /// Moves the table, and with it the user frame and the markers glued on it (they keep their
    /// user coordinates): p_robot = R · (B_rot · u + B_shift) + t.
    pub fn bump(&mut self, bump: &SimBump) {
        self.translation += self.rotation * bump.shift_mm();
        self.rotation *= bump.rotation().into_inner();
    }

    pub fn user_to_robot(&self, user: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * user + self.translation
    }

    pub fn robot_to_user(&self, robot: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.transpose() * (robot - self.translation)
    }

    /// Where the tip physically goes when the controller is commanded to `commanded` (no noise).
    pub fn reached(&self, commanded: &Vector3<f64>) -> Vector3<f64> {
        self.kinematics * commanded
    }

    /// What the controller reports for a tip physically at `physical` (no noise).
    pub fn reported(&self, physical: &Vector3<f64>) -> Vector3<f64> {
        self.kinematics_inv * physical
    }

    /// Per-axis repeatability σ of the arm at robot position `p`, mm.
    pub fn repeatability_sigma(&self, p: &Vector3<f64>) -> f64 {
        let d = (p.xy() - self.sweet_spot).norm() / 100.0;
        self.sigma0 * (1.0 + self.growth * d * d)
    }

    /// Height of the bowed table (as seen at marker-top level) above user z = 0, mm: a
    /// paraboloid, `bow` at the table centre, 0 at the edge midpoints, −`bow` at the corners.
    pub fn table_bow(&self, user_xy: &Vector2<f64>) -> f64 {
        let n = (user_xy - self.table_centre).component_div(&self.table_half);
        self.bow_mm * (1.0 - n.norm_squared())
    }

    /// Lays landmark `id` on the table at `centre_user` (its user z above the marker-top
    /// plane), its grid turned `yaw_deg` about user z; a landmark of that id moves there.
    pub fn place_landmark(&mut self, id: &str, centre_user: Vector3<f64>, yaw_deg: f64) {
        self.landmarks.retain(|l| l.id != id);
        self.landmarks.push(Landmark {
            id: id.to_string(),
            centre_user,
            yaw_deg,
        });
    }

    /// Every landmark on the table, where it truly is: on the bowed surface, its normal
    /// following the surface's slope there (a landmark sees only its local plane).
    pub fn landmarks(&self) -> impl Iterator<Item = LandmarkTruth<'_>> {
        self.landmarks.iter().map(|l| {
            let xy = l.centre_user.xy();
            let n = (xy - self.table_centre).component_div(&self.table_half);
            let slope = -2.0 * self.bow_mm * n.component_div(&self.table_half);
            let normal = Vector3::new(-slope.x, -slope.y, 1.0).normalize();
            let tilt = Rotation3::rotation_between(&Vector3::z(), &normal)
                .unwrap_or_else(Rotation3::identity);
            let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), l.yaw_deg.to_radians());
            let on_table = Vector3::new(xy.x, xy.y, self.table_bow(&xy) + l.centre_user.z);
            LandmarkTruth {
                id: &l.id,
                position: self.user_to_robot(&on_table),
                rotation: self.rotation * (tilt * turn).matrix(),
            }
        })
    }

    /// The marker whose centre is at `user_xy`, placing it there on first use. Its height
    /// difference is drawn from its position and the seed, so it is the same on every visit.
    pub fn marker_top(&mut self, user_xy: &Vector2<f64>) -> f64 {
        if let Some(m) = self
            .markers
            .iter()
            .find(|m| (m.centre_user - user_xy).norm() < 1e-6)
        {
            return m.top_z;
        }
        let top_z = self.table_bow(user_xy)
            + self.marker_height_sigma_mm * noise::standard_normal_at(self.seed, user_xy);
        self.markers.push(Marker {
            centre_user: *user_xy,
            top_z,
        });
        top_z
    }

    /// Height of the surface under `user_xy` (user z, mm): a marker's top inside its footprint,
    /// otherwise the bare table one block height lower.
    fn surface_z(&self, user_xy: &Vector2<f64>) -> f64 {
        self.markers
            .iter()
            .find(|m| {
                let d = user_xy - m.centre_user;
                d.x.abs() <= self.marker_half.x && d.y.abs() <= self.marker_half.y
            })
            .map_or_else(
                || self.table_bow(user_xy) - self.marker_block_height_mm,
                |m| m.top_z,
            )
    }

    /// Distance from the tip at robot position `tip` along the tool axis (robot −z) to the
    /// surface below it, mm; negative when the tip is inside it.
    pub fn distance_down(&self, tip: &Vector3<f64>) -> f64 {
        let u = self.robot_to_user(tip);
        let dir = self.rotation.transpose() * -Vector3::z();
        // The surface is nearly level, so a few fixed-point steps find the intersection.
        let mut s = 0.0;
        for _ in 0..4 {
            let at = u + dir * s;
            s = (self.surface_z(&at.xy()) - u.z) / dir.z;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world(config: SimConfig) -> World {
        World::new(&config)
    }

    #[test]
    fn the_table_bows_up_in_the_middle_and_down_at_the_corners() {
        let w = world(SimConfig::default());
        assert!((w.table_bow(&Vector2::new(300.0, 200.0)) - 0.3).abs() < 1e-12);
        assert!(w.table_bow(&Vector2::new(650.0, 200.0)).abs() < 1e-12);
        assert!((w.table_bow(&Vector2::new(-50.0, -50.0)) + 0.3).abs() < 1e-12);
    }

    #[test]
    fn marker_heights_belong_to_the_marker_and_the_seed() {
        let xy = Vector2::new(100.0, 75.0);
        let mut a = world(SimConfig::default());
        let first = a.marker_top(&xy);
        assert_eq!(first, a.marker_top(&xy));
        assert_eq!(first, world(SimConfig::default()).marker_top(&xy));
        assert_ne!(
            first,
            world(SimConfig {
                seed: 2,
                ..SimConfig::default()
            })
            .marker_top(&xy)
        );
        assert!(
            (first - a.table_bow(&xy)).abs() < 0.1,
            "offset σ is 0.02 mm"
        );
    }

    #[test]
    fn the_probe_distance_follows_the_tilted_surface() {
        let mut w = world(SimConfig {
            table_bow_mm: 0.0,
            marker_height_sigma_mm: 0.0,
            ..SimConfig::default()
        });
        let xy = Vector2::new(200.0, 100.0);
        w.marker_top(&xy);
        let above = w.user_to_robot(&Vector3::new(xy.x, xy.y, 1.5));
        // A tilt of a few tenths of a degree changes the vertical distance by far below 1 µm.
        assert!((w.distance_down(&above) - 1.5).abs() < 1e-4);
        // Beside the marker, the bare table is one block height further down.
        let beside = w.user_to_robot(&Vector3::new(xy.x + 40.0, xy.y, 1.5));
        assert!((w.distance_down(&beside) - 21.5).abs() < 1e-3);
    }

    #[test]
    fn a_bump_moves_the_frame_along_its_own_axes() {
        let mut w = world(SimConfig::default());
        let u = Vector3::new(100.0, 50.0, 0.0);
        let before = w.user_to_robot(&u);
        w.bump(&SimBump {
            dx_mm: 2.0,
            ..SimBump::default()
        });
        // A pure shift keeps the axes: the marker is 2 mm further along user X.
        let (rotation, _) = w.frame();
        let along = rotation.transpose() * (w.user_to_robot(&u) - before);
        assert!((along - Vector3::new(2.0, 0.0, 0.0)).norm() < 1e-9);
        w.bump(&SimBump {
            rz_deg: 90.0,
            ..SimBump::default()
        });
        let (turned, _) = w.frame();
        assert!((turned.column(0) - rotation.column(1)).norm() < 1e-9);
    }

    #[test]
    fn reported_undoes_reached_and_the_error_grows_with_reach() {
        let w = world(SimConfig::default());
        let p = Vector3::new(800.0, 300.0, 50.0);
        assert!((w.reported(&w.reached(&p)) - p).norm() < 1e-9);
        let err = (w.reached(&p) - p).norm();
        assert!(
            (0.1..0.3).contains(&err),
            "0.2 mm per metre at 0.86 m: {err}"
        );
        let near = w.repeatability_sigma(&Vector3::new(600.0, 0.0, 0.0));
        let far = w.repeatability_sigma(&Vector3::new(900.0, 200.0, 0.0));
        assert!((near - 0.022).abs() < 1e-12 && far > 3.0 * near);
    }
}
