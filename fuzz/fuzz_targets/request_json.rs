//! Request bodies as `pkm serve` receives them: every question's request parsed from arbitrary
//! bytes and, when it parses, validated (the checks that run before any work). Nothing may
//! panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pkm_core::request::{
    CertifyRequest, CheckRequest, ExerciseRequest, ExportRequest, FkRequest, HolesRequest,
    OptimizeRequest, PlanRequest, PoseRequest, StudyRequest,
};

/// Parse `data` as each request type and validate what parses.
macro_rules! each_request {
    ($data:expr; $($t:ty),+) => {
        $(if let Ok(r) = serde_json::from_slice::<$t>($data) {
            let _ = r.validate();
        })+
    };
}

fuzz_target!(|data: &[u8]| {
    each_request!(data; PoseRequest, FkRequest, CheckRequest, ExerciseRequest, ExportRequest,
        CertifyRequest, OptimizeRequest, HolesRequest, PlanRequest, StudyRequest);
});
