-- Issue 15: `/times` and `/methods` at 100 000 sessions. Each reads the accepted sessions in
-- the order it groups them, so SQLite adds them up as it reads, with no sort: `/times` per
-- method, points, operator and ISO week (Monday); `/methods` per layout, points and method.
--
-- The expressions are written exactly as `store::step_time_sums` and `store::method_figures`
-- write them: SQLite uses an index on an expression only for that same expression. Both are
-- deterministic (no 'now'), as an index requires. The method is a stored name, so methods
-- added later group the same way.
CREATE INDEX calib_sessions_times ON calib_sessions(
    status, method, json_array_length(layout_markers_json), operator_id,
    date(created_at, '-6 days', 'weekday 1'));

CREATE INDEX calib_sessions_methods ON calib_sessions(
    status, layout_name, json_array_length(layout_markers_json), method, frame_version_id);
