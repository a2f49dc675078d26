//! Bearer-token authentication against a real server: with
//! `STOCKBRIDGE_TOKEN` set every route but health and readiness needs the
//! token; without it nothing does.

use crate::service_support::*;

const TOKEN: &str = "s3cret-token-for-tests";

#[test]
fn with_a_token_every_route_but_health_needs_it() {
    let dir = TempDir::new();
    let server = Server::start_on(
        &dir.0.join("jobs.sqlite"),
        &[],
        &[("STOCKBRIDGE_TOKEN", TOKEN)],
    );
    assert_eq!(server.get("/healthz").status, 200);
    assert_eq!(server.get("/readyz").status, 200);
    for path in [
        "/metrics",
        "/openapi.json",
        "/v1/catalog/conductors",
        "/v1/optimisations",
    ] {
        let a = server.get(path);
        let p = assert_problem(&a, 401);
        assert_eq!(a.header("www-authenticate"), Some("Bearer"), "{path}: {p}");
    }
    assert_problem(&server.post("/v1/modes", &quick_modes_case()), 401);
    let wrong = server.send("GET", "/metrics", &[("authorization", "Bearer nope")], None);
    assert_problem(&wrong, 401);
    let basic = server.send(
        "GET",
        "/metrics",
        &[("authorization", &format!("Basic {TOKEN}"))],
        None,
    );
    assert_problem(&basic, 401);

    let bearer = format!("Bearer {TOKEN}");
    let auth = [
        ("authorization", bearer.as_str()),
        ("content-type", "application/json"),
    ];
    assert_eq!(server.send("GET", "/metrics", &auth, None).status, 200);
    let modes = server.send("POST", "/v1/modes", &auth, Some(&quick_modes_case()));
    assert_eq!(modes.status, 200, "{}", modes.body);
    // Unknown routes do not tell an anonymous caller what exists.
    assert_problem(&server.get("/v1/nothing"), 401);
}

#[test]
fn without_a_token_nothing_needs_one() {
    let dir = TempDir::new();
    let server = Server::start(&dir, &[]);
    assert_eq!(server.get("/metrics").status, 200);
    assert_eq!(server.post("/v1/modes", &quick_modes_case()).status, 200);
}
