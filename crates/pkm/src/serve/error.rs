//! The one error type of the API: an HTTP status and the core's field error as its JSON body
//! (`{"field", "value", "reason"}`); every refusal, failure and cancellation is answered by it.

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use axum::Json;
use pkm_core::error::{Error, RequestError};

/// An error answer.
#[derive(Debug, Clone)]
pub struct ApiError {
    /// Its status.
    pub status: StatusCode,
    /// Its body: the field at fault (if any), the value given and why.
    pub error: RequestError,
}

impl ApiError {
    /// `status` for `field` with `value`, because `reason`.
    pub fn new(status: StatusCode, field: &str, value: &str, reason: impl Into<String>) -> Self {
        ApiError {
            status,
            error: RequestError::new(field, value, reason.into()),
        }
    }
}

impl From<&Error> for ApiError {
    /// A failure of the core: bad input 400, cancelled 409, a failure to write 500.
    fn from(e: &Error) -> Self {
        let (status, error) = match e {
            Error::Request(r) => (StatusCode::BAD_REQUEST, r.clone()),
            Error::Interrupted => (StatusCode::CONFLICT, RequestError::new("", "", "cancelled")),
            Error::Output(m) => (
                StatusCode::INTERNAL_SERVER_ERROR,
                RequestError::new("", "", m.clone()),
            ),
            e => (
                StatusCode::BAD_REQUEST,
                RequestError::new("", "", e.to_string()),
            ),
        };
        ApiError { status, error }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.status, Json(self.error)).into_response()
    }
}
