-- A marker the layout does not have, added to an open session on the capture screen's advice
-- ("add a marker near (x, y)", issue 17): its name (A1, A2, …), where it goes on the table
-- (user frame, mm), who added it and when. A session's markers are its layout's snapshot
-- (`calib_sessions.layout_markers_json`) followed by these rows in the order they were added.
-- Append-only: a row is never changed or removed; a marker added by mistake is left untouched.
CREATE TABLE session_added_markers (
    session_id INTEGER NOT NULL REFERENCES calib_sessions(id),
    name TEXT NOT NULL,
    x_mm REAL NOT NULL,
    y_mm REAL NOT NULL,
    z_mm REAL NOT NULL,
    added_by INTEGER NOT NULL REFERENCES users(id),
    added_at TEXT NOT NULL,
    PRIMARY KEY (session_id, name)
);

-- The revision log gets the change 'marker_added' (its marker column names the marker). SQLite
-- cannot widen a CHECK, so the table is rebuilt; nothing references it.
CREATE TABLE session_changes_0021 (
    session_id INTEGER NOT NULL REFERENCES calib_sessions(id),
    revision INTEGER NOT NULL,
    -- 'captured' or 'marker_added' (marker set), 'step' (step set), 'accepted' or 'discarded'
    change TEXT NOT NULL
        CHECK (change IN ('captured', 'step', 'accepted', 'discarded', 'marker_added')),
    marker TEXT,
    step TEXT,
    changed_by INTEGER NOT NULL REFERENCES users(id),
    changed_at TEXT NOT NULL,
    PRIMARY KEY (session_id, revision)
);
INSERT INTO session_changes_0021 (session_id, revision, change, marker, step, changed_by,
    changed_at)
SELECT session_id, revision, change, marker, step, changed_by, changed_at FROM session_changes;
DROP TABLE session_changes;
ALTER TABLE session_changes_0021 RENAME TO session_changes;
