//! Request bodies as `pkm serve` receives them: every question's request parsed from arbitrary
//! bytes and, when it parses, validated (the checks that run before any work). Nothing may
//! panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use pkm_core::request::{
    CertifyRequest, CheckRequest, ExerciseRequest, ExportRequest, FkRequest, HolesRequest,
    OptimizeRequest, PlanRequest, PoseRequest, StudyRequest,
};

fn parsed<T: serde::de::DeserializeOwned>(data: &[u8]) -> Option<T> {
    serde_json::from_slice::<T>(data).ok()
}

fuzz_target!(|data: &[u8]| {
    if let Some(r) = parsed::<PoseRequest>(data) {
        let _ = r.validate();
    }
    if let Some(r) = parsed::<FkRequest>(data) {
        let _ = r.validate();
    }
    if let Some(r) = parsed::<CheckRequest>(data) {
        let _ = r.validate();
    }
    if let Some(r) = parsed::<ExerciseRequest>(data) {
        let _ = r.validate();
    }
    if let Some(r) = parsed::<ExportRequest>(data) {
        let _ = r.validate();
    }
    if let Some(r) = parsed::<CertifyRequest>(data) {
        let _ = r.validate();
    }
    if let Some(r) = parsed::<OptimizeRequest>(data) {
        let _ = r.validate();
    }
    if let Some(r) = parsed::<HolesRequest>(data) {
        let _ = r.validate();
    }
    if let Some(r) = parsed::<PlanRequest>(data) {
        let _ = r.validate();
    }
    if let Some(r) = parsed::<StudyRequest>(data) {
        let _ = r.validate();
    }
});
