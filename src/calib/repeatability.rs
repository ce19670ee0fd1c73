//! ISO 9283 positioning repeatability RP and accuracy AP, 1-D (a single-axis probe, the
//! study's Eq. 9–13) and 3-D, and RP_all over poses as the RMS (the paper's Eq. 14 misprints
//! it; its tables are the RMS).

use nalgebra::Vector3;
use serde::Serialize;

use super::{
    CalibError,
    box_stats::BoxStats,
    point::{check_number, is_plausible},
};

/// The repeatability of one pose.
#[derive(Clone, Debug, PartialEq, Serialize, utoipa::ToSchema)]
pub struct PoseRepeatability {
    pub n: usize,
    pub mean: Mean,
    /// RP = D̄ + 3σ (1-D) or l̄ + 3 S_l (3-D), mm.
    pub rp_mm: f64,
    /// |mean − commanded|, mm, when the commanded value is known.
    pub ap_mm: Option<f64>,
    /// Box plot of the readings (1-D) or of the distances l_k from the mean (3-D), mm.
    #[serde(rename = "box")]
    pub box_stats: BoxStats,
}

/// The mean reading: one value (1-D, mm) or x, y, z (3-D, mm).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, utoipa::ToSchema)]
#[serde(untagged)]
pub enum Mean {
    Reading(f64),
    Position([f64; 3]),
}

/// 1-D: readings d_k; D_k = |d_k − d̄|; RP = D̄ + 3 σ(D); AP = |d̄ − expected|.
pub fn rp_1d(
    pose: &str,
    samples: &[f64],
    expected: Option<f64>,
) -> Result<PoseRepeatability, CalibError> {
    check_samples(pose, samples.len())?;
    if let Some(k) = samples.iter().position(|d| !is_plausible(*d)) {
        check_number(&format!("{pose} sample {}", k + 1), samples[k])?;
    }
    if let Some(e) = expected {
        check_number(&format!("{pose} commanded value"), e)?;
    }
    let mean = samples.iter().sum::<f64>() / samples.len() as f64;
    let deviations: Vec<f64> = samples.iter().map(|d| (d - mean).abs()).collect();
    Ok(PoseRepeatability {
        n: samples.len(),
        mean: Mean::Reading(mean),
        rp_mm: mean_plus_three_sigma(&deviations),
        ap_mm: expected.map(|e| (mean - e).abs()),
        box_stats: BoxStats::of(samples),
    })
}

/// 3-D: l_k = |P_k − P̄|; RP = l̄ + 3 S_l; AP = |P̄ − P_commanded|.
pub fn rp_3d(
    pose: &str,
    samples: &[Vector3<f64>],
    commanded: Option<Vector3<f64>>,
) -> Result<PoseRepeatability, CalibError> {
    check_samples(pose, samples.len())?;
    if let Some(k) = samples
        .iter()
        .position(|p| !p.iter().all(|c| is_plausible(*c)))
    {
        super::point::check_vector(&format!("{pose} sample {}", k + 1), &samples[k])?;
    }
    if let Some(c) = commanded {
        super::point::check_vector(&format!("{pose} commanded position"), &c)?;
    }
    let mean = samples.iter().sum::<Vector3<f64>>() / samples.len() as f64;
    let distances: Vec<f64> = samples.iter().map(|p| (p - mean).norm()).collect();
    Ok(PoseRepeatability {
        n: samples.len(),
        mean: Mean::Position(mean.into()),
        rp_mm: mean_plus_three_sigma(&distances),
        ap_mm: commanded.map(|c| (mean - c).norm()),
        box_stats: BoxStats::of(&distances),
    })
}

/// RP_all = sqrt(Σ RP_p² / k).
pub fn rp_all(rps: &[f64]) -> f64 {
    super::quality::rms(rps)
}

fn check_samples(pose: &str, n: usize) -> Result<(), CalibError> {
    if n < 2 {
        return Err(CalibError::TooFewSamples {
            pose: pose.to_string(),
            n,
        });
    }
    Ok(())
}

/// x̄ + 3 s with the sample standard deviation (n − 1).
fn mean_plus_three_sigma(values: &[f64]) -> f64 {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    mean + 3.0 * var.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_dimensional_rp_by_hand() {
        // d = 1.0, 1.2, 1.4, 1.6: d̄ = 1.3; D = 0.3, 0.1, 0.1, 0.3; D̄ = 0.2;
        // σ = sqrt((0.01·4)/3) = 0.11547; RP = 0.2 + 3·0.11547 = 0.54641.
        let p = rp_1d("P1", &[1.0, 1.2, 1.4, 1.6], Some(1.25)).unwrap();
        assert!((p.rp_mm - (0.2 + 3.0 * (0.04f64 / 3.0).sqrt())).abs() < 1e-12);
        assert!((p.ap_mm.unwrap() - 0.05).abs() < 1e-12);
        assert_eq!(p.n, 4);
    }

    #[test]
    fn three_dimensional_rp_by_hand() {
        // Points at ±1 mm on x around (10, 0, 0): every l_k = 1, S_l = 0, RP = 1.
        let s = [Vector3::new(9.0, 0.0, 0.0), Vector3::new(11.0, 0.0, 0.0)];
        let p = rp_3d("P1", &s, Some(Vector3::new(10.0, 0.0, 3.0))).unwrap();
        assert!((p.rp_mm - 1.0).abs() < 1e-12);
        assert!((p.ap_mm.unwrap() - 3.0).abs() < 1e-12);
        assert_eq!(p.mean, Mean::Position([10.0, 0.0, 0.0]));
    }

    #[test]
    fn the_study_rp_all_is_the_rms_of_its_rows() {
        // (per-pose RP, printed RP_all) from the paper's Tables 1–5.
        let rows: [(&[f64], f64); 12] = [
            (&[0.77, 0.96, 0.47, 0.46], 0.70),
            (&[0.10, 0.05, 0.07, 0.09], 0.08),
            (&[0.36, 0.52, 0.30, 0.35], 0.39),
            (&[0.08, 0.15, 0.20, 0.19], 0.16),
            (&[1.94, 1.91, 0.64, 0.47], 1.42),
            (&[0.04, 0.14, 0.06, 0.04], 0.08),
            (&[0.11, 0.24, 0.41, 0.50, 0.22], 0.33),
            (&[0.08, 0.13, 0.19, 0.10, 0.08], 0.12),
            (&[0.04, 0.07, 0.12, 0.11, 0.05], 0.08),
            (&[0.52, 0.38, 0.49, 0.69, 0.54], 0.53),
            (&[0.31, 0.36, 0.46, 0.39, 0.19], 0.36),
            (&[0.23, 0.17, 0.20, 0.41, 0.04], 0.24),
        ];
        // The per-pose values are printed to 0.01 mm, so the RMS of them can be off by the
        // rounding of its inputs (0.005 mm) plus its own (0.005 mm).
        for (rps, printed) in rows {
            let got = rp_all(rps);
            assert!(
                (got - printed).abs() <= 0.0101,
                "{rps:?}: {got} vs {printed}"
            );
            // The paper's Eq. 14 as printed, sqrt(Σ RP / k), does not give the tables.
            let misprint = (rps.iter().sum::<f64>() / rps.len() as f64).sqrt();
            assert!((misprint - printed).abs() > 0.05, "{rps:?}");
        }
    }

    #[test]
    fn a_single_sample_is_refused_by_name() {
        let err = rp_1d("P3", &[1.0], None).unwrap_err();
        assert_eq!(
            err.to_string(),
            "pose P3 has 1 sample(s); repeatability needs at least 2 per pose (ISO 9283 uses 30)"
        );
        let err = rp_1d("P2", &[1.0, f64::NAN], None).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("P2 sample 2 is not a finite number (NaN)"),
            "{err}"
        );
    }
}
