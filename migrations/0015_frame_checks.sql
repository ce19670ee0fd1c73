-- Issue 16: a frame checked in one touch, the station's check settings, and the simulator's
-- bumps. All three are append-only: a check, a setting and a bump are facts of their moment.
--
-- `webhook_events` is rebuilt for the new event kind `frame.check_failed` (SQLite cannot
-- alter a CHECK). sqlx runs this file in one transaction with foreign keys on, where they
-- cannot be switched off; deferred instead, the deliveries pointing at the events are orphaned
-- by the DROP and matched again by the INSERT before the commit checks them.
PRAGMA defer_foreign_keys = ON;

-- One touched marker compared with M · u of a frame version. The deviation is the measured
-- robot position minus M · u, in user axes (mm); passed = deviation_mm <= tolerance_mm.
CREATE TABLE frame_checks (
    id               INTEGER PRIMARY KEY,
    frame_version_id INTEGER NOT NULL REFERENCES frame_versions(id),
    marker           TEXT    NOT NULL,
    user_json        TEXT    NOT NULL,
    robot_json       TEXT    NOT NULL,
    source           TEXT    NOT NULL CHECK (source IN ('backend', 'manual')),
    deviation_json   TEXT    NOT NULL,
    deviation_mm     REAL    NOT NULL,
    tolerance_mm     REAL    NOT NULL CHECK (tolerance_mm > 0),
    passed           INTEGER NOT NULL CHECK (passed IN (0, 1)),
    -- When the check screen was opened (NULL over the API): the check's duration.
    opened_at        TEXT,
    checked_by       INTEGER NOT NULL REFERENCES users(id),
    checked_at       TEXT    NOT NULL
);
CREATE INDEX frame_checks_frame ON frame_checks(frame_version_id, checked_at);
CREATE INDEX frame_checks_time ON frame_checks(checked_at);

-- What a supervisor set for a station's checks; the newest row of a station is in force.
-- The check marker is all four columns or none.
CREATE TABLE station_check_settings (
    id           INTEGER PRIMARY KEY,
    station      TEXT    NOT NULL,
    marker       TEXT,
    user_json    TEXT,
    tolerance_mm REAL    CHECK (tolerance_mm IS NULL OR tolerance_mm > 0),
    set_by       INTEGER NOT NULL REFERENCES users(id),
    set_at       TEXT    NOT NULL,
    CHECK ((marker IS NULL) = (user_json IS NULL))
);
CREATE INDEX station_check_settings_station ON station_check_settings(station, id);

-- A supervisor shifted and turned the simulated table (user axes, mm and degrees), so checks
-- and re-teaching can be practised; replayed in order at every start.
CREATE TABLE sim_bumps (
    id         INTEGER PRIMARY KEY,
    robot      TEXT    NOT NULL,
    bump_json  TEXT    NOT NULL,
    bumped_by  INTEGER NOT NULL REFERENCES users(id),
    bumped_at  TEXT    NOT NULL
);
CREATE INDEX sim_bumps_robot ON sim_bumps(robot, id);

-- The webhook outbox's events, with `frame.check_failed` (once per frame version).
CREATE TABLE webhook_events_before_0015 AS SELECT * FROM webhook_events;
DROP TABLE webhook_events;
CREATE TABLE webhook_events (
    id               INTEGER PRIMARY KEY,
    kind             TEXT    NOT NULL
                     CHECK (kind IN ('frame.accepted', 'frame.due', 'frame.check_failed')),
    frame_version_id INTEGER NOT NULL REFERENCES frame_versions(id),
    payload_json     TEXT    NOT NULL,
    created_at       TEXT    NOT NULL,
    UNIQUE (kind, frame_version_id)
);
INSERT INTO webhook_events (id, kind, frame_version_id, payload_json, created_at)
    SELECT id, kind, frame_version_id, payload_json, created_at
    FROM webhook_events_before_0015;
DROP TABLE webhook_events_before_0015;
