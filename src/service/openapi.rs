//! The API contract: `api/openapi.yaml` is written by hand and compiled into
//! the binary, and `/openapi.json` serves that very document converted to
//! JSON. One source, so the served contract cannot drift from the file; the
//! service tests check that every route of the router is documented.

use std::sync::OnceLock;

/// The document as written.
pub(crate) const OPENAPI_YAML: &str = include_str!("../../api/openapi.yaml");

/// The document as JSON text, converted once.
pub(crate) fn openapi_json() -> Result<&'static str, String> {
    static JSON: OnceLock<Result<String, String>> = OnceLock::new();
    JSON.get_or_init(|| {
        let doc: serde_json::Value = serde_norway::from_str(OPENAPI_YAML)
            .map_err(|e| format!("api/openapi.yaml does not parse: {e}"))?;
        serde_json::to_string(&doc).map_err(|e| format!("api/openapi.yaml as JSON: {e}"))
    })
    .as_ref()
    .map(String::as_str)
    .map_err(Clone::clone)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_document_parses_as_openapi_3_1() {
        let doc: serde_json::Value = serde_json::from_str(super::openapi_json().unwrap()).unwrap();
        assert!(doc["openapi"].as_str().unwrap().starts_with("3.1"));
        assert!(doc["paths"].as_object().unwrap().len() >= 10);
    }
}
