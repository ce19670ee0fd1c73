//! OpenAPI schemas that utoipa cannot derive exactly: a point is exactly three numbers, and
//! the request parser refuses any other length, so the document says so.

use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, OneOfBuilder, Type};
use utoipa::openapi::{RefOr, Schema};

/// `[x, y, z]`, mm.
pub fn point() -> Schema {
    let number = ObjectBuilder::new().schema_type(Type::Number);
    Schema::Array(
        ArrayBuilder::new()
            .items(number)
            .min_items(Some(3))
            .max_items(Some(3))
            .build(),
    )
}

/// A list of [`point`]s.
pub fn points() -> Schema {
    Schema::Array(ArrayBuilder::new().items(RefOr::T(point())).build())
}

/// A repeatability reading: one number (1-D) or a [`point`] (3-D).
pub fn sample() -> Schema {
    Schema::OneOf(
        OneOfBuilder::new()
            .item(ObjectBuilder::new().schema_type(Type::Number))
            .item(point())
            .build(),
    )
}

/// A [`sample`], or `null` for none.
pub fn optional_sample() -> Schema {
    Schema::OneOf(
        OneOfBuilder::new()
            .item(ObjectBuilder::new().schema_type(Type::Null))
            .item(sample())
            .build(),
    )
}

/// At least one [`sample`].
pub fn samples() -> Schema {
    Schema::Array(
        ArrayBuilder::new()
            .items(RefOr::T(sample()))
            .min_items(Some(1))
            .build(),
    )
}
