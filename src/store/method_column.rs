//! A fit's method is stored as its name (`three_point`, `best_fit`, `affine`,
//! `single_landmark`, `multi_landmark`). The calibration
//! core knows nothing of SQL, so its `Method` learns to be a column here.

use sqlx::encode::IsNull;
use sqlx::error::BoxDynError;
use sqlx::sqlite::{Sqlite, SqliteArgumentValue, SqliteTypeInfo, SqliteValueRef};

use crate::calib::Method;

const METHODS: [Method; 5] = [
    Method::ThreePoint,
    Method::BestFit,
    Method::Affine,
    Method::SingleLandmark,
    Method::MultiLandmark,
];

/// A stored name that is no method.
#[derive(Debug, thiserror::Error)]
#[error("{0:?} is not a method (three_point, best_fit, affine, single_landmark or multi_landmark)")]
struct UnknownMethod(String);

impl sqlx::Type<Sqlite> for Method {
    fn type_info() -> SqliteTypeInfo {
        <str as sqlx::Type<Sqlite>>::type_info()
    }

    fn compatible(ty: &SqliteTypeInfo) -> bool {
        <str as sqlx::Type<Sqlite>>::compatible(ty)
    }
}

impl<'q> sqlx::Encode<'q, Sqlite> for Method {
    fn encode_by_ref(&self, buf: &mut Vec<SqliteArgumentValue<'q>>) -> Result<IsNull, BoxDynError> {
        <&str as sqlx::Encode<'q, Sqlite>>::encode(self.name(), buf)
    }
}

impl<'r> sqlx::Decode<'r, Sqlite> for Method {
    fn decode(value: SqliteValueRef<'r>) -> Result<Self, BoxDynError> {
        let name = <&str as sqlx::Decode<'r, Sqlite>>::decode(value)?;
        METHODS
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| UnknownMethod(name.to_owned()).into())
    }
}
