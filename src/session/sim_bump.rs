//! Practice in the simulator: a supervisor bumps a simulated table (shift and turn), stored
//! as an event of the simulated robot, not as a calibration, and replayed at every start
//! because the simulated world lives only in memory.

use super::{Context, SessionError};
use crate::robot::SimBump;
use crate::store::{SimBumpRow, StoreError};

impl Context<'_> {
    /// Bumps the simulated table of `robot`; 404 `not_simulated` for a real robot.
    pub async fn bump_simulator(
        &self,
        user_id: i64,
        robot: &str,
        bump: SimBump,
    ) -> Result<SimBumpRow, SessionError> {
        let sim = self
            .robot(robot)?
            .backend
            .sim()
            .ok_or_else(|| SessionError::NotSimulated(robot.into()))?;
        if let Some(problem) = bump.problem() {
            return Err(SessionError::BadBump(problem));
        }
        let id = self.store.insert_sim_bump(robot, &bump, user_id).await?;
        sim.bump(&bump);
        tracing::info!(robot, bump = id, ?bump, "simulated table bumped");
        self.store
            .sim_bump(id)
            .await?
            .ok_or_else(|| StoreError::Corrupt(format!("sim bump {id} vanished")).into())
    }

    /// The stored bumps of a simulated robot, oldest first; 404 `not_simulated` otherwise.
    pub async fn sim_bumps(&self, robot: &str) -> Result<Vec<SimBumpRow>, SessionError> {
        if self.robot(robot)?.backend.sim().is_none() {
            return Err(SessionError::NotSimulated(robot.into()));
        }
        Ok(self.store.sim_bumps(robot).await?)
    }

    /// At start: puts every simulated table back where its stored bumps left it.
    pub async fn restore_sim_bumps(&self) -> Result<usize, StoreError> {
        let mut replayed = 0;
        for robot in self.fleet.iter() {
            let Some(sim) = robot.backend.sim() else {
                continue;
            };
            for row in self.store.sim_bumps(&robot.settings.name).await? {
                sim.bump(&row.bump);
                replayed += 1;
            }
        }
        Ok(replayed)
    }
}
