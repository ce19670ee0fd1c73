-- REST API v1 (issue 5): idempotent POSTs and the webhook outbox.

-- A POST with an `Idempotency-Key` header: the first answer is kept and replayed, so a
-- retried MES call never captures twice. `principal` is the hash of the credential that sent
-- it, so one caller's key never replays another caller's answer. `status` is NULL while the
-- first request is still running.
CREATE TABLE idempotency_keys (
    id           INTEGER PRIMARY KEY,
    principal    TEXT    NOT NULL,
    key          TEXT    NOT NULL,
    route        TEXT    NOT NULL,
    request_hash TEXT    NOT NULL,
    status       INTEGER,
    content_type TEXT,
    body         BLOB,
    created_at   TEXT    NOT NULL,
    UNIQUE (principal, key, route)
);
CREATE INDEX idempotency_keys_created ON idempotency_keys(created_at);

-- One row per event (a frame version accepted, a frame fallen due); never updated.
CREATE TABLE webhook_events (
    id               INTEGER PRIMARY KEY,
    kind             TEXT    NOT NULL CHECK (kind IN ('frame.accepted', 'frame.due')),
    frame_version_id INTEGER NOT NULL REFERENCES frame_versions(id),
    payload_json     TEXT    NOT NULL,
    created_at       TEXT    NOT NULL,
    UNIQUE (kind, frame_version_id)
);

-- The outbox: one delivery per event and configured URL, retried with backoff until it is
-- delivered or gives up. Pending rows survive a restart and are picked up again.
CREATE TABLE webhook_deliveries (
    id              INTEGER PRIMARY KEY,
    event_id        INTEGER NOT NULL REFERENCES webhook_events(id),
    url             TEXT    NOT NULL,
    status          TEXT    NOT NULL CHECK (status IN ('pending', 'delivered', 'failed')),
    attempts        INTEGER NOT NULL DEFAULT 0,
    next_attempt_at TEXT    NOT NULL,
    last_error      TEXT,
    created_at      TEXT    NOT NULL,
    delivered_at    TEXT,
    UNIQUE (event_id, url)
);
CREATE INDEX webhook_deliveries_due ON webhook_deliveries(status, next_attempt_at);

-- Every attempt, for the admin's view.
CREATE TABLE webhook_attempts (
    id           INTEGER PRIMARY KEY,
    delivery_id  INTEGER NOT NULL REFERENCES webhook_deliveries(id),
    attempted_at TEXT    NOT NULL,
    http_status  INTEGER,
    error        TEXT,
    duration_ms  INTEGER NOT NULL
);
CREATE INDEX webhook_attempts_delivery ON webhook_attempts(delivery_id, id);
