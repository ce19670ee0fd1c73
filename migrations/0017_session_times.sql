-- Issue 15: the time each session spent per wizard step, kept as the visits end, so `/times`
-- and `/methods` add up one row per session instead of parsing every visit's timestamps.
--
-- A derived summary of `session_steps`, not a measurement: the triggers below keep it equal
-- to the sum of the ended visits (milliseconds, as `session::StepTimes` counts them; a visit
-- still running is counted up to "now" by the query that reads it).
CREATE TABLE session_times (
    session_id   INTEGER PRIMARY KEY REFERENCES calib_sessions(id) ON DELETE CASCADE,
    start_ms     INTEGER NOT NULL DEFAULT 0,
    placement_ms INTEGER NOT NULL DEFAULT 0,
    capture_ms   INTEGER NOT NULL DEFAULT 0,
    result_ms    INTEGER NOT NULL DEFAULT 0
);

-- The visits still running: few at any time, read for their time up to now.
CREATE INDEX session_steps_running ON session_steps(session_id) WHERE ended_at IS NULL;

-- An ended visit's milliseconds. julianday's resolution (about 0.05 ms today) rounds to the
-- exact millisecond difference of the stored ms timestamps.
CREATE TRIGGER session_times_visit_added AFTER INSERT ON session_steps
WHEN NEW.ended_at IS NOT NULL
BEGIN
    INSERT INTO session_times (session_id, start_ms, placement_ms, capture_ms, result_ms)
    SELECT NEW.session_id,
        CASE NEW.step WHEN 'start' THEN ms ELSE 0 END,
        CASE NEW.step WHEN 'placement' THEN ms ELSE 0 END,
        CASE NEW.step WHEN 'capture' THEN ms ELSE 0 END,
        CASE NEW.step WHEN 'result' THEN ms ELSE 0 END
    FROM (SELECT MAX(0, CAST(ROUND((julianday(NEW.ended_at) - julianday(NEW.started_at))
                                   * 86400000) AS INTEGER)) AS ms)
    WHERE true
    ON CONFLICT (session_id) DO UPDATE SET
        start_ms = start_ms + excluded.start_ms,
        placement_ms = placement_ms + excluded.placement_ms,
        capture_ms = capture_ms + excluded.capture_ms,
        result_ms = result_ms + excluded.result_ms;
END;

-- A visit that ends (or any later change of one): its old share out, its new share in.
CREATE TRIGGER session_times_visit_changed AFTER UPDATE OF step, started_at, ended_at, session_id
ON session_steps
BEGIN
    UPDATE session_times SET
        start_ms = start_ms - CASE OLD.step WHEN 'start' THEN ms ELSE 0 END,
        placement_ms = placement_ms - CASE OLD.step WHEN 'placement' THEN ms ELSE 0 END,
        capture_ms = capture_ms - CASE OLD.step WHEN 'capture' THEN ms ELSE 0 END,
        result_ms = result_ms - CASE OLD.step WHEN 'result' THEN ms ELSE 0 END
    FROM (SELECT MAX(0, CAST(ROUND((julianday(OLD.ended_at) - julianday(OLD.started_at))
                                   * 86400000) AS INTEGER)) AS ms)
    WHERE session_id = OLD.session_id AND OLD.ended_at IS NOT NULL;
    INSERT INTO session_times (session_id, start_ms, placement_ms, capture_ms, result_ms)
    SELECT NEW.session_id,
        CASE NEW.step WHEN 'start' THEN ms ELSE 0 END,
        CASE NEW.step WHEN 'placement' THEN ms ELSE 0 END,
        CASE NEW.step WHEN 'capture' THEN ms ELSE 0 END,
        CASE NEW.step WHEN 'result' THEN ms ELSE 0 END
    FROM (SELECT MAX(0, CAST(ROUND((julianday(NEW.ended_at) - julianday(NEW.started_at))
                                   * 86400000) AS INTEGER)) AS ms)
    WHERE NEW.ended_at IS NOT NULL
    ON CONFLICT (session_id) DO UPDATE SET
        start_ms = start_ms + excluded.start_ms,
        placement_ms = placement_ms + excluded.placement_ms,
        capture_ms = capture_ms + excluded.capture_ms,
        result_ms = result_ms + excluded.result_ms;
END;

CREATE TRIGGER session_times_visit_removed AFTER DELETE ON session_steps
WHEN OLD.ended_at IS NOT NULL
BEGIN
    UPDATE session_times SET
        start_ms = start_ms - CASE OLD.step WHEN 'start' THEN ms ELSE 0 END,
        placement_ms = placement_ms - CASE OLD.step WHEN 'placement' THEN ms ELSE 0 END,
        capture_ms = capture_ms - CASE OLD.step WHEN 'capture' THEN ms ELSE 0 END,
        result_ms = result_ms - CASE OLD.step WHEN 'result' THEN ms ELSE 0 END
    FROM (SELECT MAX(0, CAST(ROUND((julianday(OLD.ended_at) - julianday(OLD.started_at))
                                   * 86400000) AS INTEGER)) AS ms)
    WHERE session_id = OLD.session_id;
END;

-- The sessions stored before this migration.
INSERT INTO session_times (session_id, start_ms, placement_ms, capture_ms, result_ms)
SELECT session_id,
    SUM(CASE step WHEN 'start' THEN ms ELSE 0 END),
    SUM(CASE step WHEN 'placement' THEN ms ELSE 0 END),
    SUM(CASE step WHEN 'capture' THEN ms ELSE 0 END),
    SUM(CASE step WHEN 'result' THEN ms ELSE 0 END)
FROM (SELECT session_id, step,
             MAX(0, CAST(ROUND((julianday(ended_at) - julianday(started_at)) * 86400000)
                         AS INTEGER)) AS ms
      FROM session_steps WHERE ended_at IS NOT NULL)
GROUP BY session_id;
