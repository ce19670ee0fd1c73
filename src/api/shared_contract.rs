//! What every operation of the API can answer whatever its handler does, written into the
//! OpenAPI document in one place rather than in each `#[utoipa::path]`: the extractors'
//! refusals (`ApiPath`, `ApiQuery`, `ApiJson`), the `Idempotency-Key` layer on every POST, the
//! credential check, the request timeout and a server fault. An operation's own description of
//! a status, where it has one, is kept.

use utoipa::openapi::path::{Operation, Parameter, ParameterBuilder, ParameterIn};
use utoipa::openapi::schema::{ObjectBuilder, Type};
use utoipa::openapi::{
    ContentBuilder, OpenApi as OpenApiDoc, Ref, RefOr, Required, ResponseBuilder,
};

use super::error::PROBLEM_JSON;
use super::idempotency::{HEADER, KEY_PATTERN, MAX_KEY_LEN};
use super::query::NOT_BLANK;

/// Adds the shared parameters and answers to every operation of `doc`.
pub fn complete(doc: &mut OpenApiDoc) {
    for item in doc.paths.paths.values_mut() {
        let post = item.post.as_mut().map(|op| (op, true));
        let others = [
            item.get.as_mut(),
            item.put.as_mut(),
            item.patch.as_mut(),
            item.delete.as_mut(),
        ]
        .into_iter()
        .flatten()
        .map(|op| (op, false));
        for (operation, is_post) in post.into_iter().chain(others) {
            complete_operation(operation, is_post);
        }
    }
}

fn complete_operation(operation: &mut Operation, is_post: bool) {
    if is_post {
        let parameters = operation.parameters.get_or_insert_with(Vec::new);
        parameters.retain(|p| !p.name.eq_ignore_ascii_case(HEADER));
        parameters.push(idempotency_key());
        add(
            operation,
            409,
            "A request with this Idempotency-Key is still running",
        );
        add(
            operation,
            422,
            "This Idempotency-Key was used for another body",
        );
    }
    let parameters = operation.parameters.get_or_insert_with(Vec::new);
    for parameter in parameters.iter_mut() {
        bound_id(parameter);
        refuse_blank(parameter);
    }
    if !parameters.is_empty() {
        add(
            operation,
            400,
            "A path, query or header value the schema refuses",
        );
    }
    if operation.parameters.as_ref().is_some_and(Vec::is_empty) {
        operation.parameters = None;
    }
    if operation.request_body.is_some() {
        add(
            operation,
            400,
            "Malformed JSON, or a body the schema refuses",
        );
        add(operation, 413, "A body over 256 KiB");
        add(operation, 415, "A body that is not `application/json`");
    }
    if operation.security.as_ref().is_some_and(|s| !s.is_empty()) {
        add(operation, 401, "No valid credentials");
        add(
            operation,
            403,
            "The credential may not do this (a read token, a role, a browser call without its CSRF token)",
        );
    }
    add(
        operation,
        500,
        "A fault of the server; the log has the details",
    );
    add(
        operation,
        503,
        "The server took longer than the request timeout (60 s), or a robot does not answer",
    );
}

/// The header every POST honours, with the bounds the layer enforces.
fn idempotency_key() -> Parameter {
    ParameterBuilder::new()
        .name("Idempotency-Key")
        .parameter_in(ParameterIn::Header)
        .required(Required::False)
        .description(Some(
            "Replays the first answer (kept 24 h) for a retried call with the same key and body",
        ))
        .schema(Some(
            ObjectBuilder::new()
                .schema_type(Type::String)
                .min_length(Some(1))
                .max_length(Some(MAX_KEY_LEN))
                .pattern(Some(KEY_PATTERN)),
        ))
        .build()
}

/// Ids are row ids: positive 64-bit integers (a larger number is refused as a bad path).
fn bound_id(parameter: &mut Parameter) {
    if parameter.parameter_in != ParameterIn::Path {
        return;
    }
    if let Some(RefOr::T(utoipa::openapi::Schema::Object(schema))) = parameter.schema.as_mut()
        && schema.schema_type == Type::Integer.into()
    {
        schema.minimum = Some(1.into());
        schema.maximum = Some(i64::MAX.into());
    }
}

/// A free-text query parameter is refused blank (`ApiQuery`): left out means "any".
fn refuse_blank(parameter: &mut Parameter) {
    if parameter.parameter_in != ParameterIn::Query {
        return;
    }
    if let Some(RefOr::T(utoipa::openapi::Schema::Object(schema))) = parameter.schema.as_mut()
        && schema.schema_type == Type::String.into()
        && schema.format.is_none()
        && schema.enum_values.is_none()
    {
        schema.pattern = Some(NOT_BLANK.to_owned());
    }
}

/// Documents `status` as a problem document unless the operation describes it already.
fn add(operation: &mut Operation, status: u16, description: &str) {
    let problem = ContentBuilder::new()
        .schema(Some(Ref::from_schema_name("Problem")))
        .build();
    operation
        .responses
        .responses
        .entry(status.to_string())
        .or_insert_with(|| {
            RefOr::T(
                ResponseBuilder::new()
                    .description(description)
                    .content(PROBLEM_JSON, problem)
                    .build(),
            )
        });
}
