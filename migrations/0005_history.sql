-- Supervisor history (issue 7). Every history index ends in created_at (SQLite appends the
-- rowid, which is calib_sessions.id), so "newest first" with the keyset cursor
-- (created_at, id) is read straight off an index for each single filter, with no sort.
-- 0001 covers the date range, station, operator, method, outcome and robot + station + frame;
-- a filter on the robot alone or on the frame name alone needs its own.
CREATE INDEX calib_sessions_robot ON calib_sessions(robot, created_at);
CREATE INDEX calib_sessions_frame_name ON calib_sessions(frame_name, created_at);
