-- uframe data model. Timestamps are UTC RFC 3339 text with milliseconds
-- (e.g. 2025-01-31T09:15:02.123Z), so they sort as text.
-- Anything calibrated is append-only: a frame version is never updated or deleted;
-- a recalibration inserts a new version, with who accepted it and when.

CREATE TABLE users (
    id            INTEGER PRIMARY KEY,
    name          TEXT    NOT NULL UNIQUE COLLATE NOCASE,
    role          TEXT    NOT NULL CHECK (role IN ('operator', 'supervisor', 'admin')),
    password_hash TEXT    NOT NULL,
    pin_hash      TEXT,
    created_at    TEXT    NOT NULL,
    created_by    INTEGER REFERENCES users(id)
);

CREATE TABLE auth_sessions (
    id         INTEGER PRIMARY KEY,
    token_hash TEXT    NOT NULL UNIQUE,
    user_id    INTEGER NOT NULL REFERENCES users(id),
    csrf_token TEXT    NOT NULL,
    created_at TEXT    NOT NULL,
    expires_at TEXT    NOT NULL
);
CREATE INDEX auth_sessions_expiry ON auth_sessions(expires_at);

-- Machine tokens for the REST API (issue 5).
CREATE TABLE api_tokens (
    id         INTEGER PRIMARY KEY,
    name       TEXT    NOT NULL,
    scope      TEXT    NOT NULL CHECK (scope IN ('read', 'write')),
    token_hash TEXT    NOT NULL UNIQUE,
    created_by INTEGER NOT NULL REFERENCES users(id),
    created_at TEXT    NOT NULL,
    revoked_at TEXT
);

-- Custom layouts defined by supervisors; the built-in ones live in code (src/layouts.rs).
CREATE TABLE layouts (
    id          INTEGER PRIMARY KEY,
    name        TEXT    NOT NULL UNIQUE,
    description TEXT    NOT NULL DEFAULT '',
    created_by  INTEGER NOT NULL REFERENCES users(id),
    created_at  TEXT    NOT NULL
);

CREATE TABLE layout_markers (
    layout_id INTEGER NOT NULL REFERENCES layouts(id),
    idx       INTEGER NOT NULL,
    name      TEXT    NOT NULL,
    x         REAL    NOT NULL,
    y         REAL    NOT NULL,
    z         REAL    NOT NULL DEFAULT 0,
    PRIMARY KEY (layout_id, idx),
    UNIQUE (layout_id, name)
);

CREATE TABLE frame_versions (
    id           INTEGER PRIMARY KEY,
    robot        TEXT    NOT NULL,
    station      TEXT    NOT NULL,
    frame_name   TEXT    NOT NULL,
    version      INTEGER NOT NULL,
    matrix_json  TEXT    NOT NULL,
    method       TEXT    NOT NULL,
    points       INTEGER NOT NULL,
    rms_mm       REAL,
    quality_json TEXT    NOT NULL,
    session_id   INTEGER REFERENCES calib_sessions(id),
    accepted_by  INTEGER NOT NULL REFERENCES users(id),
    accepted_at  TEXT    NOT NULL,
    UNIQUE (robot, station, frame_name, version)
);
CREATE INDEX frame_versions_accepted ON frame_versions(accepted_at);

-- The wizard's sessions; the layout's markers are snapshotted, so a later edit of a
-- custom layout never changes what a past session measured.
CREATE TABLE calib_sessions (
    id                  INTEGER PRIMARY KEY,
    robot               TEXT    NOT NULL,
    station             TEXT    NOT NULL,
    frame_name          TEXT    NOT NULL,
    layout_name         TEXT    NOT NULL,
    layout_markers_json TEXT    NOT NULL,
    method              TEXT    NOT NULL,
    status              TEXT    NOT NULL CHECK (status IN ('open', 'accepted', 'discarded')),
    step                TEXT    NOT NULL,
    operator_id         INTEGER NOT NULL REFERENCES users(id),
    created_at          TEXT    NOT NULL,
    updated_at          TEXT    NOT NULL,
    frame_version_id    INTEGER REFERENCES frame_versions(id)
);
-- History filters (issue 7): newest first, by robot / station / frame, operator, method, outcome.
CREATE INDEX calib_sessions_created ON calib_sessions(created_at);
CREATE INDEX calib_sessions_frame ON calib_sessions(robot, station, frame_name, created_at);
CREATE INDEX calib_sessions_station ON calib_sessions(station, created_at);
CREATE INDEX calib_sessions_operator ON calib_sessions(operator_id, created_at);
CREATE INDEX calib_sessions_method ON calib_sessions(method, created_at);
CREATE INDEX calib_sessions_status ON calib_sessions(status, created_at);

-- The start and end of each wizard step, for the time per step.
-- A step visited twice (back from the result to recapture a point) has two rows.
CREATE TABLE session_steps (
    id         INTEGER PRIMARY KEY,
    session_id INTEGER NOT NULL REFERENCES calib_sessions(id),
    step       TEXT    NOT NULL,
    started_at TEXT    NOT NULL,
    ended_at   TEXT
);
CREATE INDEX session_steps_session ON session_steps(session_id, id);

-- A redo inserts a new row; the newest row per marker is the active capture.
CREATE TABLE captures (
    id          INTEGER PRIMARY KEY,
    session_id  INTEGER NOT NULL REFERENCES calib_sessions(id),
    marker      TEXT    NOT NULL,
    x           REAL    NOT NULL,
    y           REAL    NOT NULL,
    z           REAL    NOT NULL,
    spread_mm   REAL,
    burst_json  TEXT,
    source      TEXT    NOT NULL CHECK (source IN ('backend', 'manual')),
    captured_by INTEGER NOT NULL REFERENCES users(id),
    captured_at TEXT    NOT NULL
);
CREATE INDEX captures_session ON captures(session_id, marker, id);

CREATE TABLE solutions (
    id          INTEGER PRIMARY KEY,
    session_id  INTEGER NOT NULL REFERENCES calib_sessions(id),
    method      TEXT    NOT NULL,
    result_json TEXT    NOT NULL,
    created_at  TEXT    NOT NULL
);
CREATE INDEX solutions_session ON solutions(session_id, id);
CREATE INDEX frame_versions_session ON frame_versions(session_id);
