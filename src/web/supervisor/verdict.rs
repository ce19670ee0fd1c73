//! A stored verdict as the supervisor's pages show it: its level as a word on a coloured
//! label (never colour alone), its headline and explanation, or why there is none.

use super::super::pages::mm;
use crate::session::{Level, Verdict};

pub(super) struct VerdictView {
    /// `green`, `amber`, `red`, or `none`: the label's CSS class.
    pub level: &'static str,
    /// The label's text.
    pub label: &'static str,
    pub headline: String,
    pub explanation: String,
    /// Expected error and ratio, where the verdict has them.
    pub figures: Option<String>,
}

impl VerdictView {
    /// `fitted`: the session has a fit, so a missing verdict predates stored verdicts.
    pub fn of(verdict: Option<&Verdict>, fitted: bool) -> Self {
        let Some(v) = verdict else {
            let headline = if fitted {
                "verdict not recorded"
            } else {
                "no fit yet"
            };
            return Self {
                level: "none",
                label: "NONE",
                headline: headline.into(),
                explanation: String::new(),
                figures: None,
            };
        };
        Self {
            level: v.level.as_str(),
            label: match v.level {
                Level::Green => "GREEN",
                Level::Amber => "AMBER",
                Level::Red => "RED",
            },
            headline: v.headline.clone(),
            explanation: v.explanation.clone(),
            figures: v.expected_error_mm.map(|e| {
                let ratio = v
                    .ratio
                    .map(|r| format!(", {r:.1} × the robot's reference repeatability"))
                    .unwrap_or_default();
                format!("expected positioning error {} mm{ratio}", mm(e))
            }),
        }
    }
}
