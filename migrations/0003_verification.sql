-- Verification and reference runs (issue 6), ISO 9283.
-- Samples are append-only and committed as they are taken. A run's lifecycle is a list of
-- events (the newest is its status), so nothing measured is ever updated in place.
CREATE TABLE verification_runs (
    id               INTEGER PRIMARY KEY,
    -- reference: robot coordinates commanded straight, no frame; frame_fixed: the accepted
    -- frame; reteach: the frame re-taught every cycle (the study's procedure).
    kind             TEXT    NOT NULL CHECK (kind IN ('reference', 'frame_fixed', 'reteach')),
    robot            TEXT    NOT NULL,
    frame_version_id INTEGER REFERENCES frame_versions(id),
    session_id       INTEGER REFERENCES calib_sessions(id),
    measurement      TEXT    NOT NULL CHECK (measurement IN ('probe_1d', 'external_3d')),
    cycles           INTEGER NOT NULL,
    -- The verify::RunSpec as JSON: poses, targets, method and markers for a re-teach.
    spec_json        TEXT    NOT NULL,
    created_by       INTEGER NOT NULL REFERENCES users(id),
    created_at       TEXT    NOT NULL
);
CREATE INDEX verification_runs_frame ON verification_runs(frame_version_id, id);
CREATE INDEX verification_runs_robot ON verification_runs(robot, kind, id);
CREATE INDEX verification_runs_session ON verification_runs(session_id, id);

CREATE TABLE verification_samples (
    run_id      INTEGER NOT NULL REFERENCES verification_runs(id),
    -- The slot of the sample in the run: (cycle − 1) × poses + pose index, from 0.
    seq         INTEGER NOT NULL,
    cycle       INTEGER NOT NULL,
    pose        TEXT    NOT NULL,
    -- The verify::Sample as JSON (target, reading in mm, any Eq. 15 offset).
    sample_json TEXT    NOT NULL,
    taken_at    TEXT    NOT NULL,
    PRIMARY KEY (run_id, seq)
);

CREATE TABLE verification_events (
    id      INTEGER PRIMARY KEY,
    run_id  INTEGER NOT NULL REFERENCES verification_runs(id),
    status  TEXT    NOT NULL CHECK (status IN ('running', 'paused', 'cancelled', 'interrupted', 'completed', 'discarded')),
    by_user INTEGER REFERENCES users(id),
    at      TEXT    NOT NULL
);
CREATE INDEX verification_events_run ON verification_events(run_id, id);

-- The result of a completed run, written once when it completes.
CREATE TABLE verification_results (
    run_id              INTEGER PRIMARY KEY REFERENCES verification_runs(id),
    rp_all_mm           REAL    NOT NULL,
    reference_rp_all_mm REAL,
    ratio_to_reference  REAL,
    -- The verify::RunResult as JSON: RP, AP and box statistics per pose.
    result_json         TEXT    NOT NULL,
    computed_at         TEXT    NOT NULL
);

-- Hold-out checks: one extra marker, not used in the fit, touched to measure the target error.
CREATE TABLE holdout_checks (
    id               INTEGER PRIMARY KEY,
    frame_version_id INTEGER REFERENCES frame_versions(id),
    session_id       INTEGER REFERENCES calib_sessions(id),
    marker           TEXT    NOT NULL,
    user_x REAL NOT NULL, user_y REAL NOT NULL, user_z REAL NOT NULL,
    robot_x REAL NOT NULL, robot_y REAL NOT NULL, robot_z REAL NOT NULL,
    -- |M · u − captured|, mm.
    error_mm         REAL    NOT NULL,
    checked_by       INTEGER NOT NULL REFERENCES users(id),
    checked_at       TEXT    NOT NULL
);
CREATE INDEX holdout_checks_frame ON holdout_checks(frame_version_id, id);
