-- Landmark captures (issue 18): a session on a landmark layout captures what the wrist
-- camera detected. Its `captures` row holds the detected centre (x, y, z: robot frame, mm),
-- so the newest row per marker is still the active capture and a recapture still replaces
-- it; this row adds the detection's orientation and what the camera saw. Append-only, like
-- the captures it belongs to.
CREATE TABLE landmark_captures (
    capture_id       INTEGER PRIMARY KEY REFERENCES captures(id),
    -- The id the detector read off the landmark; NULL from one that does not say.
    seen_id          TEXT,
    -- The detected axes in the robot frame: a 3 × 3 rotation, row-major, as a JSON array of
    -- three rows (columns: the landmark's x, y and normal).
    rotation_json    TEXT    NOT NULL,
    -- From the camera to the landmark's centre, mm; NULL for a detection sent by the API.
    distance_mm      REAL,
    -- Between the line of sight and the landmark's normal, degrees; NULL as distance_mm.
    view_angle_deg   REAL
);
