-- The verdict (level, headline, explanation, expected error mm, ratio) as the session computed
-- it: with each fit when it is computed, and with the frame version when it is accepted, so
-- the history shows what the operator was told. JSON of `session::Verdict`; NULL on rows from
-- before this migration ("verdict not recorded").
ALTER TABLE solutions ADD COLUMN verdict_json TEXT
    CHECK (verdict_json IS NULL
        OR json_extract(verdict_json, '$.level') IN ('green', 'amber', 'red'));
ALTER TABLE frame_versions ADD COLUMN verdict_json TEXT
    CHECK (verdict_json IS NULL
        OR json_extract(verdict_json, '$.level') IN ('green', 'amber', 'red'));
