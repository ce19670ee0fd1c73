-- A station's required positioning accuracy over its work area (expected RP of a re-taught
-- frame, mm), set by a supervisor. Append-only: the newest row of a station is in force; a
-- row with NULL clears the target.
CREATE TABLE station_targets (
    id          INTEGER PRIMARY KEY,
    station     TEXT    NOT NULL,
    accuracy_mm REAL    CHECK (accuracy_mm IS NULL OR accuracy_mm > 0),
    set_by      INTEGER NOT NULL REFERENCES users(id),
    set_at      TEXT    NOT NULL
);
CREATE INDEX station_targets_station ON station_targets(station, id);
