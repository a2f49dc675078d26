//! Every answer the service gives validates against the contract it serves.
//!
//! Each test drives a real server through the answers it can provoke and
//! checks each against what `/openapi.json` declares for that operation and
//! status: the status is documented, the media type is one of the
//! response's, the headers it marks `required` are sent, and the body
//! validates against the schema (JSON Schema 2020-12, the dialect of
//! OpenAPI 3.1, by the `jsonschema` crate, formats checked).
//!
//! Strictly: at test time every object schema that lists `properties` gets
//! `unevaluatedProperties: false`, so a field the server sends and the
//! contract does not declare fails here. The document itself stays open,
//! because a client must ignore fields it does not know, so adding one is not
//! a breaking change; the strictness is the tests'.
//!
//! Each test lists the (operation, status) pairs it provokes and checks it
//! validated exactly those; `the_plans_cover_every_documented_answer` checks
//! that the lists, with the few answers no test can provoke (each with its
//! reason), are every answer the document declares.

use crate::service_openapi::{yaml_document, METHODS};
use crate::service_support::*;
use jsonschema::{Draft, Registry, Validator};
use std::cell::RefCell;
use std::collections::{BTreeSet, HashMap};
use std::time::Duration;

/// The base URI the served document is registered under, so its own
/// `#/components/...` references resolve inside it.
const DOC_URI: &str = "urn:stockbridge:openapi";

/// A body that stops coming needs a client that holds its connection open
/// mid-body; `service_hostile` provokes it over raw TCP.
const STALLED_BODY: &str =
    "408 needs a client that stops mid-body (tests/service/service_hostile.rs)";
/// A 500 is a defect or a numerical breakdown.
const DEFECT: &str = "no request is known to make the computation fail";
/// SQLite cannot be made to fail from outside the process.
const STORE_DOWN: &str = "the job store cannot be made to fail from outside";

/// Answers the document declares that no test can provoke, and why.
const NOT_PROVOKED: &[(&str, u16, &str)] = &[
    ("modes", 408, STALLED_BODY),
    ("response", 408, STALLED_BODY),
    ("impedance", 408, STALLED_BODY),
    ("identify", 408, STALLED_BODY),
    ("submitOptimisation", 408, STALLED_BODY),
    ("submitLine", 408, STALLED_BODY),
    ("modes", 500, DEFECT),
    ("response", 500, DEFECT),
    ("impedance", 500, DEFECT),
    ("identify", 500, DEFECT),
    ("getOptimisation", 500, DEFECT),
    ("getLine", 500, DEFECT),
    ("submitOptimisation", 503, STORE_DOWN),
    ("listOptimisations", 503, STORE_DOWN),
    ("getOptimisation", 503, STORE_DOWN),
    ("cancelOptimisation", 503, STORE_DOWN),
    ("submitLine", 503, STORE_DOWN),
    ("listLines", 503, STORE_DOWN),
    ("getLine", 503, STORE_DOWN),
    ("cancelLine", 503, STORE_DOWN),
    // Not ready while shutting down: the listener stops taking requests at
    // the same moment, so no new request sees it.
    ("ready", 503, STORE_DOWN),
];

/// `analysis_answers_match_the_contract`.
const ANALYSIS_PLAN: &[(&str, u16)] = &[
    ("modes", 200),
    ("modes", 400),
    ("modes", 422),
    ("response", 200),
    ("response", 400),
    ("response", 422),
    ("impedance", 200),
    ("impedance", 400),
    ("impedance", 422),
    ("identify", 200),
    ("identify", 400),
    ("identify", 422),
    ("conductors", 200),
    ("dampers", 200),
    ("health", 200),
    ("ready", 200),
    ("metrics", 200),
    ("openapi", 200),
];

/// `limit_answers_match_the_contract`.
const LIMITS_PLAN: &[(&str, u16)] = &[
    ("modes", 413),
    ("response", 413),
    ("impedance", 413),
    ("identify", 413),
    ("submitOptimisation", 413),
    ("submitLine", 413),
    ("modes", 415),
    ("response", 415),
    ("impedance", 415),
    ("identify", 415),
    ("submitOptimisation", 415),
    ("submitLine", 415),
    ("modes", 503),
    ("response", 503),
    ("impedance", 503),
    ("identify", 503),
];

/// `auth_answers_match_the_contract`.
const AUTH_PLAN: &[(&str, u16)] = &[
    ("modes", 401),
    ("response", 401),
    ("impedance", 401),
    ("identify", 401),
    ("submitOptimisation", 401),
    ("listOptimisations", 401),
    ("getOptimisation", 401),
    ("cancelOptimisation", 401),
    ("submitLine", 401),
    ("listLines", 401),
    ("getLine", 401),
    ("cancelLine", 401),
    ("conductors", 401),
    ("dampers", 401),
    ("metrics", 401),
    ("openapi", 401),
    ("health", 200),
    ("ready", 200),
];

/// `job_answers_match_the_contract`.
const JOBS_PLAN: &[(&str, u16)] = &[
    ("submitOptimisation", 202),
    ("submitOptimisation", 400),
    ("submitOptimisation", 422),
    ("submitOptimisation", 429),
    ("listOptimisations", 200),
    ("listOptimisations", 400),
    ("getOptimisation", 200),
    ("getOptimisation", 400),
    ("getOptimisation", 404),
    ("getOptimisation", 409),
    ("cancelOptimisation", 200),
    ("cancelOptimisation", 404),
    ("cancelOptimisation", 409),
];

/// `line_answers_match_the_contract`.
const LINES_PLAN: &[(&str, u16)] = &[
    ("submitLine", 202),
    ("submitLine", 400),
    ("submitLine", 415),
    ("submitLine", 422),
    ("submitLine", 429),
    ("listLines", 200),
    ("listLines", 400),
    ("getLine", 200),
    ("getLine", 400),
    ("getLine", 404),
    ("getLine", 409),
    ("cancelLine", 200),
    ("cancelLine", 404),
    ("cancelLine", 409),
    // A line's id is not an optimisation's.
    ("getOptimisation", 404),
];

/// `failed_job_answers_match_the_contract`.
const FAILED_JOB_PLAN: &[(&str, u16)] = &[("submitOptimisation", 202), ("getOptimisation", 200)];

/// The document with `unevaluatedProperties: false` in every object schema
/// that lists `properties` and says nothing of others.
fn strict(v: &Value) -> Value {
    match v {
        Value::Object(map) => {
            let mut out: serde_json::Map<String, Value> =
                map.iter().map(|(k, c)| (k.clone(), strict(c))).collect();
            let lists_properties = map.get("properties").is_some_and(Value::is_object);
            let open_said = map.contains_key("additionalProperties")
                || map.contains_key("unevaluatedProperties");
            if lists_properties && !open_said {
                out.insert("unevaluatedProperties".into(), Value::Bool(false));
            }
            Value::Object(out)
        }
        Value::Array(items) => Value::Array(items.iter().map(strict).collect()),
        other => other.clone(),
    }
}

/// A JSON pointer as a URI fragment (RFC 6901 §6).
fn fragment(pointer: &str) -> String {
    pointer
        .bytes()
        .map(|b| match b {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'.' | b'_' | b'~' | b'/' => {
                (b as char).to_string()
            }
            _ => format!("%{b:02X}"),
        })
        .collect()
}

fn escape(token: &str) -> String {
    token.replace('~', "~0").replace('/', "~1")
}

/// The contract as one server serves it, and what the answers checked against it covered.
pub struct Contract {
    doc: Value,
    registry: Registry<'static>,
    validators: RefCell<HashMap<String, Validator>>,
    checked: RefCell<BTreeSet<(String, u16)>>,
}

impl Contract {
    /// The document `server` serves at `/openapi.json`, made strict.
    pub fn served_by(server: &Server) -> Contract {
        let served = server.get("/openapi.json");
        assert_eq!(served.status, 200, "{}", served.body);
        Self::from_document(&served.json())
    }

    fn from_document(doc: &Value) -> Contract {
        let doc = strict(doc);
        let registry = Registry::new()
            .draft(Draft::Draft202012)
            .add(DOC_URI, doc.clone())
            .and_then(|b| b.prepare())
            .unwrap_or_else(|e| panic!("the served document as a JSON Schema resource: {e}"));
        Contract {
            doc,
            registry,
            validators: RefCell::default(),
            checked: RefCell::default(),
        }
    }

    /// The validator of the schema at `pointer` in the document.
    fn validate(&self, pointer: &str, instance: &Value) -> Vec<String> {
        let mut validators = self.validators.borrow_mut();
        let validator = validators.entry(pointer.to_string()).or_insert_with(|| {
            jsonschema::options()
                .with_draft(Draft::Draft202012)
                .with_registry(&self.registry)
                .should_validate_formats(true)
                .build(&json!({"$ref": format!("{DOC_URI}#{}", fragment(pointer))}))
                .unwrap_or_else(|e| panic!("schema at {pointer}: {e}"))
        });
        validator
            .iter_errors(instance)
            .map(|e| format!("at `{}`: {e}", e.instance_path()))
            .collect()
    }

    /// The documented path template `path` (query stripped) falls under, and its operation.
    fn operation(&self, method: &str, path: &str) -> (String, &Value) {
        let path = path.split('?').next().unwrap();
        let segments: Vec<&str> = path.split('/').collect();
        for (template, item) in self.doc["paths"].as_object().unwrap() {
            let t: Vec<&str> = template.split('/').collect();
            let matches = t.len() == segments.len()
                && t.iter()
                    .zip(&segments)
                    .all(|(t, s)| t == s || (t.starts_with('{') && t.ends_with('}')));
            if let (true, Some(op)) = (matches, item.get(method.to_lowercase())) {
                return (template.clone(), op);
            }
        }
        panic!("{method} {path}: not in the contract")
    }

    /// Send a request and check its answer against the contract.
    pub fn call(
        &self,
        server: &Server,
        method: &str,
        path: &str,
        headers: &[(&str, &str)],
        body: Option<&str>,
    ) -> Answer {
        let answer = server.send(method, path, headers, body);
        self.check(method, path, &answer);
        answer
    }

    pub fn get(&self, server: &Server, path: &str) -> Answer {
        self.call(server, "GET", path, &[], None)
    }

    pub fn post(&self, server: &Server, path: &str, body: &str) -> Answer {
        let json = [("content-type", "application/json")];
        self.call(server, "POST", path, &json, Some(body))
    }

    pub fn delete(&self, server: &Server, path: &str) -> Answer {
        self.call(server, "DELETE", path, &[], None)
    }

    /// Check one answer to `method path` against what the contract declares.
    pub fn check(&self, method: &str, path: &str, answer: &Answer) {
        let (template, op) = self.operation(method, path);
        let id = op["operationId"].as_str().unwrap().to_string();
        let at = format!("{method} {path} ({id}) answered {}", answer.status);
        let status = answer.status.to_string();
        let mut pointer = format!(
            "/paths/{}/{}/responses/{status}",
            escape(&template),
            method.to_lowercase()
        );
        let mut response = op["responses"]
            .get(&status)
            .unwrap_or_else(|| panic!("{at}: status not documented; body {}", answer.body));
        if let Some(target) = response.get("$ref").and_then(Value::as_str) {
            pointer = target.trim_start_matches('#').to_string();
            response = self.doc.pointer(&pointer).unwrap();
        }
        self.check_headers(&at, response, answer);
        self.check_body(&at, &pointer, response, answer);
        self.checked.borrow_mut().insert((id, answer.status));
    }

    fn check_headers(&self, at: &str, response: &Value, answer: &Answer) {
        let Some(headers) = response.get("headers").and_then(Value::as_object) else {
            return;
        };
        for (name, header) in headers {
            if header["required"] == true {
                assert!(
                    answer.header(name).is_some(),
                    "{at}: no {name} header, which the contract requires"
                );
            }
        }
    }

    fn check_body(&self, at: &str, pointer: &str, response: &Value, answer: &Answer) {
        let Some(content) = response.get("content").and_then(Value::as_object) else {
            assert!(
                answer.body.is_empty(),
                "{at}: a body the contract has no content for"
            );
            return;
        };
        let media = answer
            .header("content-type")
            .and_then(|c| c.split(';').next())
            .map(str::trim)
            .unwrap_or_else(|| panic!("{at}: no Content-Type"));
        assert!(
            content.contains_key(media),
            "{at}: {media} is not among the documented {:?}",
            content.keys().collect::<Vec<_>>()
        );
        let instance = if media.ends_with("json") {
            answer.json()
        } else {
            Value::String(answer.body.clone())
        };
        let schema = format!("{pointer}/content/{}/schema", escape(media));
        let errors = self.validate(&schema, &instance);
        let mut body = answer.body.clone();
        body.truncate(2000);
        assert!(
            errors.is_empty(),
            "{at}: the {media} body does not match {schema}:\n  {}\nbody: {body}",
            errors.join("\n  ")
        );
    }

    /// A refusal no operation documents (an unknown path, a method the path
    /// does not take): checked against the Problem schema alone.
    pub fn check_problem(&self, answer: &Answer, status: u16) {
        assert_problem(answer, status);
        let errors = self.validate("/components/schemas/Problem", &answer.json());
        assert!(errors.is_empty(), "{status}: {errors:?} in {}", answer.body);
    }

    /// Check that the answers checked were exactly `plan`.
    pub fn assert_checked(&self, plan: &[(&str, u16)]) {
        let planned: BTreeSet<(String, u16)> =
            plan.iter().map(|(op, s)| (op.to_string(), *s)).collect();
        let checked = self.checked.borrow();
        let missing: Vec<_> = planned.difference(&checked).collect();
        let unplanned: Vec<_> = checked.difference(&planned).collect();
        assert!(
            missing.is_empty() && unplanned.is_empty(),
            "planned but not checked: {missing:?}; checked but not planned: {unplanned:?}"
        );
    }
}

/// (operationId, status) of every answer the document declares.
fn documented_answers(doc: &Value) -> BTreeSet<(String, u16)> {
    let mut answers = BTreeSet::new();
    for item in doc["paths"].as_object().unwrap().values() {
        for method in METHODS {
            let Some(op) = item.get(method) else { continue };
            for status in op["responses"].as_object().unwrap().keys() {
                answers.insert((
                    op["operationId"].as_str().unwrap().to_string(),
                    status.parse().unwrap(),
                ));
            }
        }
    }
    answers
}

#[test]
fn the_plans_cover_every_documented_answer() {
    let documented = documented_answers(&yaml_document());
    let mut covered = BTreeSet::new();
    for plan in [
        ANALYSIS_PLAN,
        LIMITS_PLAN,
        AUTH_PLAN,
        JOBS_PLAN,
        LINES_PLAN,
        FAILED_JOB_PLAN,
    ] {
        covered.extend(plan.iter().map(|(op, s)| (op.to_string(), *s)));
    }
    let excused: BTreeSet<(String, u16)> = NOT_PROVOKED
        .iter()
        .map(|(op, s, _)| (op.to_string(), *s))
        .collect();
    let both: Vec<_> = covered.intersection(&excused).collect();
    assert!(both.is_empty(), "provoked and excused at once: {both:?}");
    let all: BTreeSet<_> = covered.union(&excused).cloned().collect();
    let uncovered: Vec<_> = documented.difference(&all).collect();
    let undocumented: Vec<_> = all.difference(&documented).collect();
    assert!(
        uncovered.is_empty(),
        "documented answers no test provokes or excuses: {uncovered:?}"
    );
    assert!(
        undocumented.is_empty(),
        "planned answers the document does not declare: {undocumented:?}"
    );
}

/// Object schemas that list no properties accept any field; only the
/// OpenAPI document itself is meant to be one.
#[test]
fn every_object_schema_lists_its_properties() {
    fn walk(v: &Value, at: &str, free: &mut Vec<String>) {
        match v {
            Value::Object(map) => {
                let object = map.get("type") == Some(&json!("object"));
                let said = [
                    "properties",
                    "additionalProperties",
                    "allOf",
                    "oneOf",
                    "anyOf",
                ]
                .iter()
                .any(|k| map.contains_key(*k));
                if object && !said {
                    free.push(at.to_string());
                }
                for (k, c) in map {
                    walk(c, &format!("{at}/{}", escape(k)), free);
                }
            }
            Value::Array(items) => {
                for (i, c) in items.iter().enumerate() {
                    walk(c, &format!("{at}/{i}"), free);
                }
            }
            _ => {}
        }
    }
    let mut free = Vec::new();
    walk(&yaml_document(), "", &mut free);
    assert_eq!(free, ["/components/schemas/OpenApiDocument"]);
}

/// The strict document refuses what the open one accepts: an undeclared
/// field, inside a `$ref`, inside a `oneOf`.
#[test]
fn the_strict_contract_refuses_undeclared_fields() {
    let contract = Contract::from_document(&yaml_document());
    let status = "/components/schemas/Status";
    assert!(contract
        .validate(status, &json!({"status": "ok"}))
        .is_empty());
    let errors = contract.validate(status, &json!({"status": "ok", "extra": 1}));
    assert!(errors.iter().any(|e| e.contains("extra")), "{errors:?}");
    let job = json!({
        "id": "j", "status": "running", "created_at": "2026-01-01T00:00:00Z",
        "started_at": null, "finished_at": null, "attempts": 1, "href": "/v1/optimisations/j",
        "progress": {"fraction": 0.5, "evaluations": 3, "best_ratio": null, "phase": "search", "pace": 1}
    });
    let errors = contract.validate("/components/schemas/Job", &job);
    assert!(errors.iter().any(|e| e.contains("pace")), "{errors:?}");
    let mut dated = job.clone();
    dated["progress"].as_object_mut().unwrap().remove("pace");
    assert!(contract
        .validate("/components/schemas/Job", &dated)
        .is_empty());
    dated["created_at"] = json!("yesterday");
    let errors = contract.validate("/components/schemas/Job", &dated);
    assert!(errors.iter().any(|e| e.contains("date-time")), "{errors:?}");
}

/// Every example request of `api/examples/` is a valid request body.
#[test]
fn every_example_request_matches_its_schema() {
    let contract = Contract::from_document(&yaml_document());
    for (path, item) in contract.doc["paths"].as_object().unwrap() {
        let Some(post) = item.get("post") else {
            continue;
        };
        let content = &post["requestBody"]["content"]["application/json"];
        let schema = format!(
            "/paths/{}/post/requestBody/content/application~1json/schema",
            escape(path)
        );
        for example in content["examples"].as_object().unwrap().values() {
            let file = example["externalValue"].as_str().unwrap();
            let body: Value = serde_json::from_str(&repo_file(&format!("api/{file}"))).unwrap();
            let errors = contract.validate(&schema, &body);
            assert!(errors.is_empty(), "POST {path} example {file}: {errors:?}");
        }
    }
}

/// A response case with a wind climate, so the fatigue summary is in the answer.
fn response_with_fatigue() -> String {
    let mut case: Value = serde_json::from_str(&repo_file("api/examples/response.json")).unwrap();
    case["wind"]["distribution"] = json!({"weibull": {"shape": 2.0, "scale_m_s": 4.0}});
    case.to_string()
}

#[test]
fn analysis_answers_match_the_contract() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    let c = Contract::served_by(&server);

    let quick = quick_modes_case();
    assert_eq!(c.post(&server, "/v1/modes", &quick).status, 200);
    assert_eq!(c.post(&server, "/v1/modes", "{\"conductor\": ").status, 400);
    assert_eq!(
        c.post(&server, "/v1/modes", "{\"conductor\": 3}").status,
        422
    );

    let response = repo_file("api/examples/response.json");
    let fatigue = response_with_fatigue();
    let mut all: Value = serde_json::from_str(&quick).unwrap();
    all["response"] = json!({"detail": "all", "points": 8});
    let mut modal = all.clone();
    modal["response"]["model"] = json!("modal");
    let mut harmonic = all.clone();
    harmonic["response"] = json!({"model": "harmonic_balance", "governing": 1});
    for body in [
        &response,
        &fatigue,
        &all.to_string(),
        &modal.to_string(),
        &harmonic.to_string(),
    ] {
        let a = c.post(&server, "/v1/response", body);
        assert_eq!(a.status, 200, "{}", a.body);
    }
    assert!(c.post(&server, "/v1/response", &fatigue).json()["fatigue"]["worst"].is_object());
    for query in ["?format=svg", "?format=svg&plot=envelope", "?format=text"] {
        let a = c.post(&server, &format!("/v1/response{query}"), &response);
        assert_eq!(a.status, 200, "{query}: {}", a.body);
    }
    for accept in ["image/svg+xml", "text/plain"] {
        let headers = [("content-type", "application/json"), ("accept", accept)];
        let a = c.call(&server, "POST", "/v1/response", &headers, Some(&response));
        assert_eq!(a.status, 200, "{accept}: {}", a.body);
    }
    assert_eq!(
        c.post(&server, "/v1/response?plot=bars", &response).status,
        400
    );
    assert_eq!(c.post(&server, "/v1/response", "{}").status, 422);

    let impedance = repo_file("api/examples/impedance.json");
    assert_eq!(
        c.post(&server, "/v1/dampers/impedance", &impedance).status,
        200
    );
    assert_eq!(
        c.post(&server, "/v1/dampers/impedance?format=svg", &impedance)
            .status,
        200
    );
    let record = &server.get("/v1/catalog/dampers").json()["dampers"][0];
    let mut anonymous = record.clone();
    anonymous.as_object_mut().unwrap().remove("id");
    // A listing's `origin` belongs to the catalogue, not to the record.
    assert_eq!(
        anonymous.as_object_mut().unwrap().remove("origin"),
        Some(json!("built-in"))
    );
    let by_record = json!({"damper": anonymous, "points": 5}).to_string();
    let a = c.post(&server, "/v1/dampers/impedance", &by_record);
    assert_eq!(a.status, 200, "{}", a.body);
    assert_eq!(c.post(&server, "/v1/dampers/impedance", "[").status, 400);
    assert_eq!(
        c.post(&server, "/v1/dampers/impedance", "{\"damper\": \"none\"}")
            .status,
        422
    );

    let identify = repo_file("api/examples/identify.json");
    for query in ["", "?format=svg"] {
        let a = c.post(&server, &format!("/v1/dampers/identify{query}"), &identify);
        assert_eq!(a.status, 200, "{query}: {}", a.body);
    }
    assert_eq!(c.post(&server, "/v1/dampers/identify", "{").status, 400);
    assert_eq!(c.post(&server, "/v1/dampers/identify", "{}").status, 422);

    for path in [
        "/v1/catalog/conductors",
        "/v1/catalog/dampers",
        "/healthz",
        "/readyz",
        "/metrics",
        "/openapi.json",
    ] {
        assert_eq!(c.get(&server, path).status, 200, "{path}");
    }
    c.check_problem(&server.get("/v1/nothing-here"), 404);
    c.check_problem(&server.get("/v1/modes"), 405);
    c.assert_checked(ANALYSIS_PLAN);
}

#[test]
fn limit_answers_match_the_contract() {
    let dir = TempDir::new();
    let args = [
        "--max-body-bytes",
        "4000",
        "--request-timeout-s",
        "0.000001",
        // The work budget defaults to the time limit; admit the work so the timer refuses it.
        "--max-request-work-s",
        "60",
    ];
    let server = Server::start(&dir, &args);
    let c = Contract::served_by(&server);
    let padded = format!(
        "{}{}",
        repo_file("api/examples/optimisation.json"),
        " ".repeat(4000)
    );
    for path in [
        "/v1/modes",
        "/v1/response",
        "/v1/dampers/impedance",
        "/v1/dampers/identify",
        "/v1/optimisations",
        "/v1/lines",
    ] {
        assert_eq!(c.post(&server, path, &padded).status, 413, "{path}");
        let text = [("content-type", "text/plain")];
        let a = c.call(&server, "POST", path, &text, Some("{}"));
        assert_eq!(a.status, 415, "{path}");
    }
    // Past the request time limit (a microsecond, the timer's tick is a
    // millisecond): each of these computes for tens of milliseconds.
    let mut case: Value = serde_json::from_str(&repo_file("api/examples/response.json")).unwrap();
    case["modes"] = json!({"count": 100});
    case["response"] = json!({"points": 2000});
    let slow = case.to_string();
    let impedance = json!({"damper": "thesis-4r", "points": 2000}).to_string();
    // Compact, to stay under this server's 4000-byte body limit.
    let identify: Value = serde_json::from_str(&repo_file("api/examples/identify.json")).unwrap();
    let identify = identify.to_string();
    for (path, body) in [
        ("/v1/modes", &slow),
        ("/v1/response", &slow),
        ("/v1/dampers/impedance", &impedance),
        ("/v1/dampers/identify", &identify),
    ] {
        let a = c.post(&server, path, body);
        assert_eq!(a.status, 503, "{path}: {}", a.body);
    }
    c.assert_checked(LIMITS_PLAN);
}

#[test]
fn auth_answers_match_the_contract() {
    let dir = TempDir::new();
    let db = dir.0.join("jobs.sqlite");
    let server = Server::start_on(&db, &[], &[("STOCKBRIDGE_TOKEN", "s3cret")]);
    let served = server.send(
        "GET",
        "/openapi.json",
        &[("authorization", "Bearer s3cret")],
        None,
    );
    let c = Contract::from_document(&served.json());
    for (path, item) in yaml_document()["paths"].as_object().unwrap() {
        for method in METHODS {
            if item.get(method).is_none() {
                continue;
            }
            let concrete = path.replace("{id}", "some-job");
            let body = (method == "post").then_some("{}");
            let a = c.call(&server, &method.to_uppercase(), &concrete, &[], body);
            let open = ["/healthz", "/readyz"].contains(&path.as_str());
            assert_eq!(a.status, if open { 200 } else { 401 }, "{method} {path}");
        }
    }
    c.assert_checked(AUTH_PLAN);
}

fn finished(job: &Value) -> bool {
    ["succeeded", "failed", "cancelled"].contains(&job["status"].as_str().unwrap())
}

/// Poll a job until `done`, checking every answer on the way.
fn poll(c: &Contract, server: &Server, href: &str, done: impl Fn(&Value) -> bool) -> Value {
    let deadline = std::time::Instant::now() + Duration::from_secs(120);
    loop {
        let job = c.get(server, href).json();
        if done(&job) {
            return job;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "job never got there: {job}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// An optimisation heavy enough to be caught queued or running.
fn heavy_optimisation() -> String {
    let mut v: Value = serde_json::from_str(&small_optimisation()).unwrap();
    v["search"] =
        json!({"max_per_end": 3, "scenarios": {"tension_rts_percent": [15, 20, 25]}, "seed": 7});
    v.to_string()
}

#[test]
fn job_answers_match_the_contract() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--workers", "1", "--queue", "1"]);
    let c = Contract::served_by(&server);

    let key = [
        ("content-type", "application/json"),
        ("idempotency-key", "span-12"),
    ];
    let small = small_optimisation();
    let a = c.call(&server, "POST", "/v1/optimisations", &key, Some(&small));
    assert_eq!(a.status, 202, "{}", a.body);
    let href = a.header("location").unwrap().to_string();
    let replay = c.call(&server, "POST", "/v1/optimisations", &key, Some(&small));
    assert_eq!(replay.header("idempotent-replayed"), Some("true"));
    let done = poll(&c, &server, &href, finished);
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(c.get(&server, &format!("{href}?format=svg")).status, 200);
    assert_eq!(c.get(&server, &format!("{href}?format=png")).status, 400);
    assert_eq!(c.delete(&server, &href).status, 409);

    // One job running, one queued, and the queue is full.
    let heavy = heavy_optimisation();
    let running = c.post(&server, "/v1/optimisations", &heavy);
    let running = running.header("location").unwrap().to_string();
    poll(&c, &server, &running, |j| j["status"] != "queued");
    let queued = c.post(&server, "/v1/optimisations", &heavy);
    assert_eq!(queued.json()["status"], "queued", "{}", queued.body);
    let queued = queued.header("location").unwrap().to_string();
    assert_eq!(c.post(&server, "/v1/optimisations", &heavy).status, 429);
    for query in [
        "",
        "?status=running",
        "?limit=1",
        "?status=queued&limit=100",
    ] {
        let a = c.get(&server, &format!("/v1/optimisations{query}"));
        assert_eq!(a.status, 200, "{query}: {}", a.body);
    }
    assert_eq!(c.get(&server, "/v1/optimisations?limit=0").status, 400);
    assert_eq!(c.get(&server, &format!("{queued}?format=svg")).status, 409);
    for href in [&queued, &running] {
        assert_eq!(c.delete(&server, href).status, 200);
    }
    poll(&c, &server, &running, |j| j["status"] == "cancelled");

    assert_eq!(c.post(&server, "/v1/optimisations", "[1, 2").status, 400);
    assert_eq!(
        c.post(&server, "/v1/optimisations", "{\"span\": 1}").status,
        422
    );
    assert_eq!(c.get(&server, "/v1/optimisations/no-such-job").status, 404);
    assert_eq!(
        c.delete(&server, "/v1/optimisations/no-such-job").status,
        404
    );
    c.assert_checked(JOBS_PLAN);
}

/// A line of three spans, two of them equal: two quick computations.
fn small_line() -> String {
    let mut line: Value = serde_json::from_str(&small_optimisation()).unwrap();
    let span = line.as_object_mut().unwrap().remove("span").unwrap();
    let mut other = span.clone();
    other["length_m"] = json!(300);
    line["spans"] = json!([
        {"id": "T1-T2", "length_m": span["length_m"], "tension": span["tension"]},
        {"id": "T2-T3", "length_m": other["length_m"], "tension": other["tension"]},
        {"id": "T3-T4", "length_m": span["length_m"], "tension": span["tension"]},
    ]);
    line.to_string()
}

#[test]
fn line_answers_match_the_contract() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--workers", "1", "--queue", "1"]);
    let c = Contract::served_by(&server);
    let json_type = [
        ("content-type", "application/json"),
        ("idempotency-key", "line-1"),
    ];
    let line = small_line();
    let a = c.call(&server, "POST", "/v1/lines", &json_type, Some(&line));
    assert_eq!(a.status, 202, "{}", a.body);
    let href = a.header("location").unwrap().to_string();
    assert!(href.starts_with("/v1/lines/"), "{href}");
    let replay = c.call(&server, "POST", "/v1/lines", &json_type, Some(&line));
    assert_eq!(replay.header("idempotent-replayed"), Some("true"));
    let done = poll(&c, &server, &href, finished);
    assert_eq!(done["status"], "succeeded", "{done}");
    let result = &done["result"];
    assert_eq!(result["summary"]["spans"], 3, "{result}");
    assert_eq!(result["summary"]["computations"], 2, "{result}");
    let table = c.call(&server, "GET", &href, &[("accept", "text/csv")], None);
    assert_eq!(table.status, 200);
    let rows: Vec<&str> = table.body.lines().collect();
    assert_eq!(rows.len(), 4, "{}", table.body);
    assert!(rows[1].starts_with("T1-T2,"), "{}", table.body);
    assert_eq!(c.get(&server, &format!("{href}?format=text")).status, 200);
    assert_eq!(c.get(&server, &format!("{href}?format=svg")).status, 400);
    assert_eq!(c.delete(&server, &href).status, 409);
    // An optimisation is not a line, nor the reverse.
    let id = href.trim_start_matches("/v1/lines/");
    assert_eq!(
        c.get(&server, &format!("/v1/optimisations/{id}")).status,
        404
    );

    // The span table as CSV; with the queue full, a third line waits its turn: 429.
    let csv = "id,length_m,rts_percent,conductor\nA1,372,20,acsr-240-40\nA2,380,22,acsr-240-40\n";
    let csv_type = [("content-type", "text/csv")];
    let running = c.call(&server, "POST", "/v1/lines", &csv_type, Some(csv));
    assert_eq!(running.status, 202, "{}", running.body);
    let running = running.header("location").unwrap().to_string();
    poll(&c, &server, &running, |j| j["status"] != "queued");
    let queued = c.call(&server, "POST", "/v1/lines", &csv_type, Some(csv));
    assert_eq!(queued.json()["status"], "queued", "{}", queued.body);
    let queued = queued.header("location").unwrap().to_string();
    assert_eq!(
        c.call(&server, "POST", "/v1/lines", &csv_type, Some(csv))
            .status,
        429
    );
    for query in ["", "?status=running", "?limit=1"] {
        let a = c.get(&server, &format!("/v1/lines{query}"));
        assert_eq!(a.status, 200, "{query}: {}", a.body);
    }
    let listed = c.get(&server, "/v1/lines?limit=100").json();
    assert_eq!(listed["jobs"].as_array().unwrap().len(), 3, "{listed}");
    assert_eq!(c.get(&server, "/v1/lines?limit=0").status, 400);
    assert_eq!(c.get(&server, &format!("{queued}?format=csv")).status, 409);
    for href in [&queued, &running] {
        assert_eq!(c.delete(&server, href).status, 200);
    }

    // All bad rows at once, with their row and column.
    let bad = "id,length_m,rts_percent,conductor\nB1,-5,20,acsr-240-40\nB2,300,200,acsr-240-40\n";
    let refused = c.call(&server, "POST", "/v1/lines", &csv_type, Some(bad));
    assert_eq!(refused.status, 422, "{}", refused.body);
    let problem = refused.json();
    let paths = error_paths(&problem);
    assert!(paths.len() >= 2, "{problem}");
    assert!(paths.iter().any(|p| p.contains("row 2")), "{problem}");
    assert!(paths.iter().any(|p| p.contains("row 3")), "{problem}");
    let text_type = [("content-type", "text/plain")];
    assert_eq!(
        c.call(&server, "POST", "/v1/lines", &text_type, Some(csv))
            .status,
        415
    );
    assert_eq!(c.post(&server, "/v1/lines", "[1, 2").status, 400);
    assert_eq!(c.get(&server, "/v1/lines/no-such-job").status, 404);
    assert_eq!(c.delete(&server, "/v1/lines/no-such-job").status, 404);
    c.assert_checked(LINES_PLAN);
}

#[test]
fn failed_job_answers_match_the_contract() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &["--job-timeout-s", "0.3"]);
    let c = Contract::served_by(&server);
    let a = c.post(&server, "/v1/optimisations", &heavy_optimisation());
    let href = a.header("location").unwrap().to_string();
    let done = poll(&c, &server, &href, finished);
    assert_eq!(done["status"], "failed", "{done}");
    assert!(done["error"]["message"].is_string(), "{done}");
    c.assert_checked(FAILED_JOB_PLAN);
}
