//! The contract: `/openapi.json` is exactly `api/openapi.yaml`, every route
//! of the router is documented (and every documented operation is routed),
//! every response has a description, every POST route has an example
//! request in `api/examples/` that the server accepts, and every text of the
//! document parses to what was written (a plain YAML scalar in a flow
//! mapping ends at its first comma). Answers against the schemas:
//! `service_contract`.

use crate::service_support::*;
use std::collections::BTreeSet;

/// The HTTP methods an OpenAPI path item may document.
pub(crate) const METHODS: [&str; 5] = ["get", "post", "put", "patch", "delete"];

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

/// `api/openapi.yaml` as the server parses it.
pub(crate) fn yaml_document() -> Value {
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

/// Where YAML cut a text short, by what it left behind: an unquoted scalar
/// in a flow mapping ends at its first comma, and the rest becomes a key
/// with a null value (`{description: zero, to peak.}` is `{description:
/// zero, "to peak.": null}`); a ` #` starts a comment. So no value of the
/// document is null, and every description and summary ends with its full
/// stop.
fn cut_texts(v: &Value, at: &str, found: &mut Vec<String>) {
    match v {
        Value::Object(map) => {
            for (k, child) in map {
                let here = format!("{at}/{k}");
                match child {
                    Value::Null => found.push(format!("{here}: null (the tail of a cut text?)")),
                    Value::String(text)
                        if (k == "description" || k == "summary")
                            && !text.trim_end().ends_with('.') =>
                    {
                        found.push(format!("{here}: {text:?} has no full stop"))
                    }
                    _ => cut_texts(child, &here, found),
                }
            }
        }
        Value::Array(items) => {
            for (i, child) in items.iter().enumerate() {
                cut_texts(child, &format!("{at}/{i}"), found);
            }
        }
        _ => {}
    }
}

#[test]
fn no_text_of_the_document_was_cut() {
    let mut found = Vec::new();
    cut_texts(&yaml_document(), "", &mut found);
    assert!(
        found.is_empty(),
        "texts YAML cut short (quote them):\n  {}",
        found.join("\n  ")
    );
    // The detector itself, on the text that was cut before.
    let cut: Value = serde_norway::from_str(
        "x_m: {type: number, description: Bending amplitude at 89 mm, peak to peak.}",
    )
    .unwrap();
    let mut found = Vec::new();
    cut_texts(&cut, "", &mut found);
    assert_eq!(found.len(), 2, "{found:?}");
}

/// The description of a property, or of the schema it refers to.
fn description<'a>(doc: &'a Value, schema: &'a Value) -> Option<&'a str> {
    schema["description"].as_str().or_else(|| {
        let target = schema["$ref"].as_str()?.trim_start_matches('#');
        doc.pointer(target)?["description"].as_str()
    })
}

/// Every amplitude, strain and stress says its convention in words: a name
/// with a `pp` part is described as "peak to peak", one with `zp` as "zero
/// to peak" (the factor of 2 between them is the mistake that matters).
#[test]
fn every_amplitude_states_its_convention() {
    fn walk(doc: &Value, v: &Value, at: &str, wrong: &mut Vec<String>, checked: &mut usize) {
        match v {
            Value::Object(map) => {
                if let Some(Value::Object(properties)) = map.get("properties") {
                    for (name, schema) in properties {
                        let parts: Vec<&str> = name.split('_').collect();
                        for (part, words) in [("pp", "peak to peak"), ("zp", "zero to peak")] {
                            if parts.contains(&part) {
                                *checked += 1;
                                let text = description(doc, schema).unwrap_or("");
                                if !text.contains(words) {
                                    wrong.push(format!(
                                        "{at}/properties/{name}: {text:?} does not say {words:?}"
                                    ));
                                }
                            }
                        }
                    }
                }
                for (k, child) in map {
                    walk(doc, child, &format!("{at}/{k}"), wrong, checked);
                }
            }
            Value::Array(items) => {
                for (i, c) in items.iter().enumerate() {
                    walk(doc, c, &format!("{at}/{i}"), wrong, checked);
                }
            }
            _ => {}
        }
    }
    let doc = yaml_document();
    let (mut wrong, mut checked) = (Vec::new(), 0);
    walk(&doc, &doc, "", &mut wrong, &mut checked);
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    assert!(checked >= 10, "only {checked} amplitudes found");
}
