//! "Add a marker near (x, y)" (issue 17): a marker the layout does not have, added to an open
//! session of a plane fit on the advice ([`calib::new_marker`]) or by an API client, then
//! touched like the layout's own. It is named A1, A2, … (the first such name the session does
//! not have), lies on the table (user z = 0), and is refused outside the work area or nearer
//! than [`MIN_SPACING_MM`] to a marker of the session. Stored append-only with who and when;
//! the session's markers are its layout's followed by those added.

use nalgebra::Vector2;

use super::{Context, Edit, SessionError, Step};
use crate::calib::new_marker::{MAX_ADDED, MIN_SPACING_MM, PlaceError, added_name, check_place};
use crate::calib::{self, Method};
use crate::layouts::Marker;

impl Context<'_> {
    /// Adds a marker at (`x_mm`, `y_mm`) on the table to session `id`, at its capture step.
    pub async fn add_marker(
        &self,
        edit: Edit,
        id: i64,
        (x_mm, y_mm): (f64, f64),
    ) -> Result<Marker, SessionError> {
        let session = self.open_at(id, Step::Capture, Some(edit)).await?;
        if !matches!(session.method, Method::BestFit | Method::Affine) {
            return Err(SessionError::FixedMarkers {
                method: session.method.name(),
            });
        }
        if session.added_markers >= MAX_ADDED {
            return Err(SessionError::TooManyMarkers { limit: MAX_ADDED });
        }
        calib::check_number("x of the new marker (mm)", x_mm)?;
        calib::check_number("y of the new marker (mm)", y_mm)?;
        let markers: Vec<Vector2<f64>> = session.markers.iter().map(|m| m.user_mm().xy()).collect();
        let (_, marker_area) = self.areas().await?;
        match check_place(Vector2::new(x_mm, y_mm), &markers, marker_area) {
            Ok(()) => {}
            Err(PlaceError::Outside { area }) => {
                return Err(SessionError::OutsideWorkArea { x_mm, y_mm, area });
            }
            Err(PlaceError::TooClose { near, distance_mm }) => {
                return Err(SessionError::TooCloseToMarker {
                    x_mm,
                    y_mm,
                    marker: session.markers[near].name.clone(),
                    distance_mm,
                    min_mm: MIN_SPACING_MM,
                });
            }
        }
        // Not a marker's name, nor the station's check marker's (a frame check of this
        // frame lists both); of n + 2 names at least one is free.
        let check = self.store.station_check_settings(&session.station).await?;
        let taken = |n: &String| {
            session.markers.iter().any(|m| &m.name == n)
                || check.marker.as_ref().is_some_and(|c| &c.name == n)
        };
        let name = (1..=session.markers.len() + 2)
            .map(added_name)
            .find(|n| !taken(n))
            .unwrap_or_default();
        let marker = Marker {
            name,
            x: x_mm,
            y: y_mm,
            z: 0.0,
        };
        self.store
            .add_session_marker(id, &marker, edit.into())
            .await?;
        tracing::info!(session = id, marker = %marker.name, x_mm, y_mm, "marker added");
        Ok(marker)
    }
}
