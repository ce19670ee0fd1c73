-- Every change of a calibration session (a capture, a step, its close) raises its revision, and
-- is written down with who made it and when. A form carries the revision its screen showed, so a
-- post from a stale screen (a second tablet, browser Back) is refused with what changed since.
ALTER TABLE calib_sessions ADD COLUMN revision INTEGER NOT NULL DEFAULT 0;

CREATE TABLE session_changes (
    session_id INTEGER NOT NULL REFERENCES calib_sessions(id),
    revision INTEGER NOT NULL,
    -- 'captured' (marker set), 'step' (step set), 'accepted' or 'discarded'
    change TEXT NOT NULL CHECK (change IN ('captured', 'step', 'accepted', 'discarded')),
    marker TEXT,
    step TEXT,
    changed_by INTEGER NOT NULL REFERENCES users(id),
    changed_at TEXT NOT NULL,
    PRIMARY KEY (session_id, revision)
);
