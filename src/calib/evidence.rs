//! What a frame's figures can judge, by method and point count: the one rule the result
//! screen, the API, the history, the drift page and the frame page all follow, so a
//! three-point frame is shown under the same words everywhere.

use serde::Serialize;

use super::Method;

/// Whether a frame's residuals judge how well its fit holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Evidence {
    /// Exactly as many points as the method needs (three for a rigid frame, four for the
    /// affine fit): the frame is exact by construction. Its residuals only show how far the
    /// touches disagree with the layout's distances (the distance check), not how well a fit
    /// holds, so no RMS or expected error judges it.
    Exact,
    /// More points than the method needs: the RMS residual and the leave-one-out errors judge
    /// how well the fit holds.
    Fitted,
}

impl Evidence {
    pub fn of(method: Method, points: usize) -> Self {
        let needed = match method {
            Method::ThreePoint | Method::BestFit => 3,
            Method::Affine => 4,
            // One landmark's pose is a whole frame; a second one is already more than needed.
            Method::SingleLandmark | Method::MultiLandmark => 1,
        };
        if points <= needed {
            Evidence::Exact
        } else {
            Evidence::Fitted
        }
    }

    /// As stored and exported: `exact` or `fitted`.
    pub fn as_str(self) -> &'static str {
        match self {
            Evidence::Exact => "exact",
            Evidence::Fitted => "fitted",
        }
    }

    /// The frame's one summary figure, as every screen shows it: the RMS residual of a
    /// fitted frame, mm; for an exact one, that nothing but the distances checks it.
    pub fn summary(self, points: i64, rms_mm: Option<f64>) -> String {
        match (self, rms_mm) {
            // Only a landmark's pose is a frame from one point.
            (Evidence::Exact, _) if points == 1 => {
                "one landmark's pose (1 point): nothing checks it".into()
            }
            (Evidence::Exact, _) => {
                format!("exact by construction ({points} points): checked by distances only")
            }
            (Evidence::Fitted, Some(rms)) => format!("RMS {rms:.2} mm"),
            (Evidence::Fitted, None) => "no fit yet".into(),
        }
    }

    /// The heading of the per-point column: residuals, or the touches' mismatch.
    pub fn residual_heading(self) -> &'static str {
        match self {
            Evidence::Exact => "Touch mismatch (mm)",
            Evidence::Fitted => "Residual (mm)",
        }
    }

    /// Why the figures of an exact frame judge nothing; none for a fitted one.
    pub fn note(self, points: usize) -> Option<String> {
        (self == Evidence::Exact).then(|| {
            format!(
                "These {points} points define the frame exactly: the touch mismatches only show how \
                 far the touches disagree with the layout's distances (the distance check), not \
                 how well a fit holds, so no RMS or expected error judges this frame. Touch a \
                 verification point, or use five markers with a best fit."
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_points_beyond_what_the_method_needs_judge_a_fit() {
        assert_eq!(Evidence::of(Method::ThreePoint, 3), Evidence::Exact);
        assert_eq!(Evidence::of(Method::BestFit, 3), Evidence::Exact);
        assert_eq!(Evidence::of(Method::BestFit, 4), Evidence::Fitted);
        assert_eq!(Evidence::of(Method::Affine, 4), Evidence::Exact);
        assert_eq!(Evidence::of(Method::Affine, 5), Evidence::Fitted);
        assert!(Evidence::Exact.summary(3, Some(0.1)).contains("exact"));
        assert!(!Evidence::Exact.summary(3, Some(0.1)).contains("RMS"));
        assert_eq!(Evidence::Fitted.summary(5, Some(0.104)), "RMS 0.10 mm");
        assert_eq!(Evidence::Fitted.note(5), None);
    }
}
