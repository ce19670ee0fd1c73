//! Every robot's connection state as the operator sees it on the home and start screens.

use crate::fleet::Fleet;
use crate::robot::ConnectionState;

/// One robot's line in the status list.
pub struct RobotStatus {
    pub name: String,
    pub connected: bool,
    /// "connected", or what is wrong and what uframe is doing about it.
    pub detail: String,
}

pub fn statuses(fleet: &Fleet) -> Vec<RobotStatus> {
    fleet
        .iter()
        .map(|robot| {
            let connection = robot.backend.watch().borrow().connection.clone();
            let detail = match &connection {
                ConnectionState::Connected => "connected".to_string(),
                ConnectionState::Lost { reason } => format!("not connected: {reason}"),
                ConnectionState::Reconnecting { attempt, reason } => {
                    format!("not connected: {reason} (retrying, attempt {attempt})")
                }
            };
            RobotStatus {
                name: robot.settings.name.clone(),
                connected: connection.reason().is_none(),
                detail,
            }
        })
        .collect()
}
