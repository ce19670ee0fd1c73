-- A red verdict ("do not use") may still be accepted by a supervisor, but only with a written
-- reason, stored with the frame version it produced. NULL: the verdict was not red.
ALTER TABLE frame_versions ADD COLUMN red_override_reason TEXT
    CHECK (red_override_reason IS NULL OR length(trim(red_override_reason)) > 0);
