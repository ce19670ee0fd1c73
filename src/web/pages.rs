//! What every page shows around its content: the signed-in user, the CSRF token for its forms,
//! and in the wizard the step indicator. Also the number formats used on all pages.

use crate::gateway::CurrentUser;
use crate::session::Step;

pub struct Chrome {
    pub user_name: String,
    pub role: String,
    pub csrf: String,
    /// Why the last action was not applied, shown above a wizard screen it was sent back to.
    pub notice: Option<String>,
}

impl From<&CurrentUser> for Chrome {
    fn from(user: &CurrentUser) -> Self {
        Self {
            user_name: user.name.clone(),
            role: user.role.to_string(),
            csrf: user.csrf_token.clone(),
            notice: None,
        }
    }
}

/// One entry of the wizard's step indicator.
pub struct StepMark {
    pub number: usize,
    pub title: &'static str,
    /// `done`, `current` or `todo` (CSS classes).
    pub state: &'static str,
}

pub fn step_marks(current: Step) -> Vec<StepMark> {
    let mut marks: Vec<StepMark> = Step::ALL
        .iter()
        .enumerate()
        .map(|(i, step)| StepMark {
            number: i + 1,
            title: step.title(),
            state: match (*step as usize).cmp(&(current as usize)) {
                std::cmp::Ordering::Less => "done",
                std::cmp::Ordering::Equal => "current",
                std::cmp::Ordering::Greater => "todo",
            },
        })
        .collect();
    marks.push(StepMark {
        number: marks.len() + 1,
        title: "Accept",
        state: "todo",
    });
    marks
}

/// Millimetres with two decimals, as the operator reads them everywhere.
pub fn mm(value: f64) -> String {
    format!("{value:.2}")
}

/// Seconds as `m:ss`.
pub fn duration(seconds: f64) -> String {
    let total = seconds.round().max(0.0) as u64;
    format!("{}:{:02}", total / 60, total % 60)
}

/// A vendor pose value: mm and degrees to 3 decimals; metres, radians and quaternions to 6.
pub fn vendor_value(field: &str, value: f64) -> String {
    if field.contains("(mm)") || field.contains('°') {
        format!("{value:.3}")
    } else {
        format!("{value:.6}")
    }
}

/// A number typed into a form field, a decimal comma read as a point; `Ok(None)` when empty.
pub fn typed_number(text: &str) -> Result<Option<f64>, std::num::ParseFloatError> {
    let text = text.trim();
    if text.is_empty() {
        return Ok(None);
    }
    text.replace(',', ".").parse().map(Some)
}
