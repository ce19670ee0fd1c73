-- A marker may be touched more than once (issue 17). `replaces`: the capture replaces every
-- earlier touch of its marker (a first capture, or a recapture: the operator's fix for a wrong
-- touch); `adds`: one more touch of the marker, fitted with those since its newest `replaces`.
-- Rows captured before this column existed replaced, as they did then. Append-only: a row's
-- touch is set when it is captured and never changed.
ALTER TABLE captures ADD COLUMN touch TEXT NOT NULL DEFAULT 'replaces'
    CHECK (touch IN ('replaces', 'adds'));
