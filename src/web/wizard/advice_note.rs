//! The capture screen's advice from the fourth touch, in words with its figures (mm): compute
//! now when the station's target is reached (the worst expected RP over the table), or the one
//! touch that lowers the mean expected RP over the table the most, or a marker to add.

use crate::session::{Action, Advice};

/// What the advice banner shows.
pub(super) struct AdviceNote {
    /// "compute", "touch", "touch_again" or "add_marker", for the banner's colour and the
    /// tests.
    pub action: &'static str,
    /// The sentence the operator reads.
    pub text: String,
    /// The marker to select for the advised touch.
    pub marker: Option<String>,
    /// Where to add a marker, user x and y, mm, as the add form is prefilled.
    pub add_at: Option<(String, String)>,
}

/// Worst-case RP figures need three decimals: a target is often a tenth of a millimetre.
fn rp(mm: f64) -> String {
    format!("{mm:.3}")
}

impl AdviceNote {
    pub(super) fn new(advice: &Advice) -> Self {
        let now = advice.now.map_or_else(
            || "no frame yet".to_string(),
            |e| format!("{} mm", rp(e.worst_mm)),
        );
        let change = match (advice.now, advice.after) {
            (Some(now), Some(after)) => format!(
                "mean {} → {} mm, worst {} → {} mm",
                rp(now.mean_mm),
                rp(after.mean_mm),
                rp(now.worst_mm),
                rp(after.worst_mm)
            ),
            (None, Some(after)) => format!(
                "then mean {} mm, worst {} mm",
                rp(after.mean_mm),
                rp(after.worst_mm)
            ),
            _ => String::new(),
        };
        let target = advice
            .target_mm
            .map(|t| {
                format!(
                    "Target {} mm not reached yet ({now} expected at worst over the table). ",
                    rp(t)
                )
            })
            .unwrap_or_default();
        match &advice.action {
            Action::Compute => Self {
                action: "compute",
                text: format!(
                    "Target reached: compute. {now} expected at worst over the table with the \
                     touches so far; the station's target is {} mm.",
                    advice.target_mm.map(rp).unwrap_or_default()
                ),
                marker: None,
                add_at: None,
            },
            Action::Touch { marker, x_mm, y_mm } => Self {
                action: "touch",
                text: format!(
                    "{target}Touch {marker} next, at ({x_mm:.1}, {y_mm:.1}) mm: of every touch it \
                     lowers the expected RP over the table most ({change})."
                ),
                marker: Some(marker.clone()),
                add_at: None,
            },
            Action::TouchAgain { marker, touches } => Self {
                action: "touch_again",
                text: format!(
                    "{target}Touch {marker} again (it has {touches} touch{}): of every touch it \
                     lowers the expected RP over the table most ({change}).",
                    if *touches == 1 { "" } else { "es" }
                ),
                marker: Some(marker.clone()),
                add_at: None,
            },
            Action::AddMarker { x_mm, y_mm } => Self {
                action: "add_marker",
                text: format!(
                    "{target}Add a marker near ({x_mm:.0}, {y_mm:.0}) mm on the table: its touch \
                     lowers the expected RP over the table more than twice as much as any touch \
                     of the markers placed ({change}). Place it, correct the position below to \
                     where it is, and add it."
                ),
                marker: None,
                add_at: Some((format!("{x_mm:.0}"), format!("{y_mm:.0}"))),
            },
        }
    }
}
