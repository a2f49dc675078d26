//! The contract: `/openapi.json` is exactly `api/openapi.yaml`, every route
//! of the router is documented (and every documented operation is routed),
//! every response has a description, and every POST route has an example
//! request in `api/examples/` that the server accepts.

use crate::service_support::*;
use std::collections::BTreeSet;

const METHODS: [&str; 5] = ["get", "post", "put", "patch", "delete"];

fn documented(doc: &Value) -> BTreeSet<(String, String)> {
    let mut ops = BTreeSet::new();
    for (path, item) in doc["paths"].as_object().unwrap() {
        for method in METHODS {
            if item.get(method).is_some() {
                ops.insert((method.to_uppercase(), path.clone()));
            }
        }
    }
    ops
}

fn yaml_document() -> Value {
    serde_norway::from_str(&repo_file("api/openapi.yaml")).expect("api/openapi.yaml parses")
}

#[test]
fn served_document_equals_the_file() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let served = server.get("/openapi.json");
    assert_eq!(served.status, 200);
    assert_eq!(served.header("content-type"), Some("application/json"));
    assert_eq!(served.json(), yaml_document());
    assert!(yaml_document()["openapi"]
        .as_str()
        .unwrap()
        .starts_with("3.1."));
}

#[test]
fn every_route_is_documented_and_every_documented_route_exists() {
    let routed: BTreeSet<(String, String)> = stockbridge::service::routes::route_list()
        .into_iter()
        .collect();
    let documented = documented(&yaml_document());
    let undocumented: Vec<_> = routed.difference(&documented).collect();
    let unrouted: Vec<_> = documented.difference(&routed).collect();
    assert!(
        undocumented.is_empty(),
        "routes missing from api/openapi.yaml: {undocumented:?}"
    );
    assert!(
        unrouted.is_empty(),
        "documented but not routed: {unrouted:?}"
    );
}

/// Every `$ref` in `v` resolves inside `doc`.
fn check_refs(doc: &Value, v: &Value, at: &str) {
    match v {
        Value::Object(map) => {
            for (k, child) in map {
                if k == "$ref" {
                    let target = child.as_str().unwrap().trim_start_matches('#');
                    assert!(
                        doc.pointer(target).is_some(),
                        "{at}: dangling $ref {target}"
                    );
                } else {
                    check_refs(doc, child, &format!("{at}/{k}"));
                }
            }
        }
        Value::Array(items) => items.iter().for_each(|c| check_refs(doc, c, at)),
        _ => {}
    }
}

#[test]
fn every_response_has_a_description_and_refs_resolve() {
    let doc = yaml_document();
    check_refs(&doc, &doc, "");
    for (path, item) in doc["paths"].as_object().unwrap() {
        for method in METHODS {
            let Some(op) = item.get(method) else { continue };
            let responses = op["responses"]
                .as_object()
                .unwrap_or_else(|| panic!("{method} {path}: no responses"));
            for (code, response) in responses {
                let response = match response.get("$ref").and_then(Value::as_str) {
                    Some(r) => doc.pointer(r.trim_start_matches('#')).unwrap(),
                    None => response,
                };
                assert!(
                    response["description"]
                        .as_str()
                        .is_some_and(|d| !d.is_empty()),
                    "{method} {path} {code}: no description"
                );
            }
        }
    }
}

#[test]
fn every_post_route_has_an_example_the_server_takes() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let doc = yaml_document();
    for (path, item) in doc["paths"].as_object().unwrap() {
        let Some(post) = item.get("post") else {
            continue;
        };
        let examples = post["requestBody"]["content"]["application/json"]["examples"]
            .as_object()
            .unwrap_or_else(|| panic!("POST {path}: no example"));
        for example in examples.values() {
            let file = example["externalValue"].as_str().unwrap();
            let body = repo_file(&format!("api/{file}"));
            let answer = server.post(path, &body);
            assert!(
                [200, 202].contains(&answer.status),
                "POST {path} with {file}: {} {}",
                answer.status,
                answer.body
            );
        }
    }
}
