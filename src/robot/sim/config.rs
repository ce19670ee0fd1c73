//! Every parameter of the simulator, with defaults that model the study's set-up: a
//! collaborative arm with a single-axis proximity probe, a work table that is not flat, and
//! aluminium markers placed by hand. Lengths are in millimetres, angles in degrees.

use serde::Deserialize;

/// The simulator's configuration. Unknown keys are refused, so a typo in a config file is an
/// error rather than a silently ignored parameter.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Robot name, as it appears in messages and the API.
    pub name: String,
    /// Seed of every random draw: the same seed and the same commands give the same readings.
    pub seed: u64,

    /// True user frame origin in the robot base frame, mm. The calibration never sees it.
    pub frame_origin_mm: [f64; 3],
    /// True user frame yaw about the robot z axis, degrees.
    pub frame_yaw_deg: f64,
    /// True tilt of the table about the robot x axis, degrees (a few tenths: tables are not level).
    pub frame_tilt_x_deg: f64,
    /// True tilt of the table about the robot y axis, degrees.
    pub frame_tilt_y_deg: f64,

    /// Per-axis standard deviation of where the tip ends up after a commanded move, mm, at the
    /// arm's sweet spot. Joint backlash and servo settling scatter the tip around the commanded
    /// point; the same backlash scatters the reported position while the arm is hand guided.
    /// 0.022 mm gives a 1-D reference RP of about 0.08 mm over the close layout (RP of a
    /// half-normal |N(0, σ)| is D̄ + 3σ_D ≈ (0.80 + 3 · 0.60) σ ≈ 2.6 σ, and the poses off the
    /// sweet spot scatter more, see `repeatability_growth_per_100mm2`).
    pub repeatability_sigma_mm: f64,
    /// Point of the workspace (robot frame x, y, mm) where the arm repeats best: its joints are
    /// mid-range there. Farther out (or folded in) backlash acts through longer lever arms.
    pub sweet_spot_mm: [f64; 2],
    /// Growth of the repeatability σ with the squared distance d from the sweet spot:
    /// σ(d) = repeatability_sigma_mm · (1 + growth · (d / 100 mm)²). Dimensionless.
    pub repeatability_growth_per_100mm2: f64,

    /// Absolute-accuracy error of the arm's kinematic model: relative scale error of reached
    /// positions about the base (e.g. 2e-4 is 0.2 mm per metre). Deterministic, the same on
    /// every visit; 0 turns it off.
    pub kinematic_scale_error: f64,
    /// Absolute-accuracy error: rotation of reached positions about the base z axis, degrees.
    pub kinematic_yaw_error_deg: f64,

    /// Speed scaling of every wait: 1.0 is real time, 0.01 a hundred times faster, 0.0 makes
    /// moves, guiding and capture bursts instantaneous (tests, `uframe simulate`).
    pub time_scale: f64,
    /// Highest commanded linear speed, mm/s; faster requests are clamped (cobot safety limits).
    pub max_speed_mm_s: f64,
    /// Speed of a jog step, mm/s.
    pub jog_speed_mm_s: f64,
    /// How long the simulated operator takes to hand guide the tip onto a marker, s.
    pub guide_time_s: f64,
    /// Interval of state updates while the robot moves, s (0.05 s is 20 Hz).
    pub state_interval_s: f64,

    /// Height of the table's bow, mm: the centre of the table stands this much above a plane
    /// through its edge midpoints, and the corners as much below it (a paraboloid).
    pub table_bow_mm: f64,
    /// Centre of the table in user coordinates (x, y), mm.
    pub table_centre_user_mm: [f64; 2],
    /// Size of the table along user x and y, mm.
    pub table_size_mm: [f64; 2],
    /// Standard deviation of the height differences between markers (machining and glue), mm.
    /// Each marker's offset is drawn from its user position and the seed, so it is the same on
    /// every visit.
    pub marker_height_sigma_mm: f64,
    /// Height of a marker block above the table, mm. Away from a marker the probe looks down
    /// onto the bare table, this much farther away.
    pub marker_block_height_mm: f64,
    /// Footprint of a marker block (user x, y), mm; the probe reads the marker top inside it.
    pub marker_size_mm: [f64; 2],

    /// Per-axis standard deviation of the hand-guiding centering error in x and y, mm (a
    /// centering tool seats the tip this well on the marker).
    pub centering_sigma_mm: f64,
    /// Standard deviation of the contact height when the tip rests on a marker, mm.
    pub contact_sigma_mm: f64,
    /// Per-axis noise of one position reading within a capture burst, mm (encoder quantisation).
    pub reading_noise_mm: f64,

    /// Lower end of the proximity probe's range, mm.
    pub probe_min_mm: f64,
    /// Upper end of the proximity probe's range, mm.
    pub probe_max_mm: f64,
    /// Standard deviation of one probe reading, mm.
    pub probe_noise_mm: f64,
    /// Whether a probe is fitted at all.
    pub has_probe: bool,
    /// Whether an external 3-D sensor (a laser tracker) watches the tip: it reports the
    /// physical tip position with `reading_noise_mm` per axis, for 3-D repeatability runs.
    pub external_3d: bool,

    /// Whether a wrist camera is fitted that finds printed landmarks (the Sawyer's RPS).
    pub has_camera: bool,
    /// Height of the camera above a landmark when it is guided over one, mm.
    pub camera_standoff_mm: f64,
    /// Half-angle of the camera's view cone about the tool axis, degrees; a landmark outside
    /// it, nearer than half the standoff or farther than three times it, is not seen.
    pub camera_half_fov_deg: f64,
    /// σ of a detection's position error within the landmark's plane, mm, at the standoff;
    /// it grows in proportion to the viewing distance.
    pub landmark_position_sigma_mm: f64,
    /// σ of its error along the landmark's normal (depth from apparent size), mm, at the
    /// standoff; it grows with the square of the viewing distance.
    pub landmark_depth_sigma_mm: f64,
    /// σ of its tilt error about each in-plane axis, degrees, seen square-on at the standoff;
    /// it grows with the viewing distance and with 1 / cos of the viewing angle. A monocular
    /// pose estimate judges tilt from the grid's perspective distortion, which is weak.
    pub landmark_tilt_sigma_deg: f64,
    /// σ of its turn error about the normal, degrees (the grid's edges fix it well).
    pub landmark_yaw_sigma_deg: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            name: "sim-1".into(),
            seed: 1,
            frame_origin_mm: [300.0, -200.0, 20.0],
            frame_yaw_deg: 4.0,
            frame_tilt_x_deg: 0.3,
            frame_tilt_y_deg: -0.2,
            repeatability_sigma_mm: 0.022,
            sweet_spot_mm: [600.0, 0.0],
            repeatability_growth_per_100mm2: 0.3,
            kinematic_scale_error: 2e-4,
            kinematic_yaw_error_deg: 0.01,
            time_scale: 1.0,
            max_speed_mm_s: 250.0,
            jog_speed_mm_s: 20.0,
            guide_time_s: 4.0,
            state_interval_s: 0.05,
            table_bow_mm: 0.3,
            table_centre_user_mm: [300.0, 200.0],
            table_size_mm: [700.0, 500.0],
            marker_height_sigma_mm: 0.02,
            marker_block_height_mm: 20.0,
            marker_size_mm: [50.0, 30.0],
            centering_sigma_mm: 0.03,
            contact_sigma_mm: 0.03,
            reading_noise_mm: 0.002,
            probe_min_mm: 0.2,
            probe_max_mm: 2.2,
            probe_noise_mm: 0.005,
            has_probe: true,
            external_3d: false,
            // Chosen so that `uframe simulate` shows the study's RPS figures (Tables 1–3:
            // RP_all 0.70 / 0.39 / 1.42 mm in x / y / z, worst far from the landmark).
            has_camera: true,
            camera_standoff_mm: 200.0,
            camera_half_fov_deg: 30.0,
            landmark_position_sigma_mm: 0.03,
            landmark_depth_sigma_mm: 0.02,
            landmark_tilt_sigma_deg: 0.15,
            landmark_yaw_sigma_deg: 0.15,
        }
    }
}

/// A simulator setting that would make the simulation meaningless, in operator language.
#[derive(Debug, thiserror::Error)]
pub enum SimConfigError {
    #[error("sim config: {key} must be a finite number ≥ 0, got {value}")]
    Negative { key: &'static str, value: f64 },
    #[error("sim config: {key} must be a finite number > 0, got {value}")]
    NotPositive { key: &'static str, value: f64 },
    #[error("sim config: the probe range {min_mm:.2} to {max_mm:.2} mm is empty")]
    EmptyProbeRange { min_mm: f64, max_mm: f64 },
}

impl SimConfig {
    /// Checks the values that would make the simulation meaningless.
    pub fn validate(&self) -> Result<(), SimConfigError> {
        let non_negative = [
            ("repeatability_sigma_mm", self.repeatability_sigma_mm),
            (
                "repeatability_growth_per_100mm2",
                self.repeatability_growth_per_100mm2,
            ),
            ("time_scale", self.time_scale),
            ("guide_time_s", self.guide_time_s),
            ("marker_height_sigma_mm", self.marker_height_sigma_mm),
            ("marker_block_height_mm", self.marker_block_height_mm),
            ("centering_sigma_mm", self.centering_sigma_mm),
            ("contact_sigma_mm", self.contact_sigma_mm),
            ("reading_noise_mm", self.reading_noise_mm),
            ("probe_noise_mm", self.probe_noise_mm),
            (
                "landmark_position_sigma_mm",
                self.landmark_position_sigma_mm,
            ),
            ("landmark_depth_sigma_mm", self.landmark_depth_sigma_mm),
            ("landmark_tilt_sigma_deg", self.landmark_tilt_sigma_deg),
            ("landmark_yaw_sigma_deg", self.landmark_yaw_sigma_deg),
        ];
        for (key, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimConfigError::Negative { key, value });
            }
        }
        let positive = [
            ("max_speed_mm_s", self.max_speed_mm_s),
            ("jog_speed_mm_s", self.jog_speed_mm_s),
            ("state_interval_s", self.state_interval_s),
            ("table_size_mm[0]", self.table_size_mm[0]),
            ("table_size_mm[1]", self.table_size_mm[1]),
            ("camera_standoff_mm", self.camera_standoff_mm),
            ("camera_half_fov_deg", self.camera_half_fov_deg),
        ];
        for (key, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(SimConfigError::NotPositive { key, value });
            }
        }
        if !(self.probe_min_mm >= 0.0 && self.probe_max_mm > self.probe_min_mm) {
            return Err(SimConfigError::EmptyProbeRange {
                min_mm: self.probe_min_mm,
                max_mm: self.probe_max_mm,
            });
        }
        Ok(())
    }
}
