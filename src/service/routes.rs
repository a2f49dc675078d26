//! The router: every route of the service, the shared state, and
//! the synchronous handlers (modes, response, impedance, identify, catalogue, health,
//! metrics, the contract). Job routes live in [`super::jobs`].
//!
//! The router is built from [`route_table`], the one list of routes, so the
//! tests can check that each of them is in `api/openapi.yaml`.

pub(crate) use super::body::Body;
use super::compute::Compute;
use super::config::Limits;
use super::jobs;
use super::metrics::{self, Metrics, Snapshot};
use super::problem::Problem;
use super::worker::{store_call, Jobs};
use super::{auth, openapi, request};
use crate::operations::catalog::{catalog_json, CatalogKind};
use crate::operations::{
    self, PreparedIdentify, PreparedImpedance, PreparedModes, PreparedResponse, ResponseOutputs,
};
use axum::extract::{DefaultBodyLimit, Query, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode, Uri};
use axum::middleware::from_fn_with_state;
use axum::response::{IntoResponse, Response};
use axum::routing::{delete, get, post, MethodRouter};
use axum::{Json, Router};
use serde::Deserialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// What every handler can reach.
#[derive(Clone)]
pub struct AppState {
    pub compute: Arc<Compute>,
    pub jobs: Arc<Jobs>,
    pub metrics: Arc<Metrics>,
    pub limits: Arc<Limits>,
    pub token: Option<Arc<str>>,
    /// False once shutdown has begun (readiness turns 503).
    pub ready: Arc<AtomicBool>,
}

/// One route: method, path template (axum syntax) and handler.
pub(crate) struct Route {
    pub method: Method,
    pub path: &'static str,
    pub handler: MethodRouter<AppState>,
}

fn route(method: Method, path: &'static str, handler: MethodRouter<AppState>) -> Route {
    Route {
        method,
        path,
        handler,
    }
}

/// Every route the server answers.
pub(crate) fn route_table() -> Vec<Route> {
    vec![
        route(Method::POST, "/v1/modes", post(modes)),
        route(Method::POST, "/v1/response", post(response)),
        route(Method::POST, "/v1/dampers/impedance", post(impedance)),
        route(Method::POST, "/v1/dampers/identify", post(identify)),
        route(Method::POST, "/v1/optimisations", post(jobs::submit)),
        route(Method::GET, "/v1/optimisations", get(jobs::list)),
        route(Method::GET, "/v1/optimisations/{id}", get(jobs::get)),
        route(
            Method::DELETE,
            "/v1/optimisations/{id}",
            delete(jobs::cancel),
        ),
        route(Method::POST, "/v1/lines", post(jobs::submit_line)),
        route(Method::GET, "/v1/lines", get(jobs::list_lines)),
        route(Method::GET, "/v1/lines/{id}", get(jobs::get_line)),
        route(Method::DELETE, "/v1/lines/{id}", delete(jobs::cancel_line)),
        route(Method::GET, "/v1/catalog/conductors", get(conductors)),
        route(Method::GET, "/v1/catalog/dampers", get(dampers)),
        route(Method::GET, "/healthz", get(healthz)),
        route(Method::GET, "/readyz", get(readyz)),
        route(Method::GET, "/metrics", get(metrics_text)),
        route(Method::GET, "/openapi.json", get(openapi_doc)),
    ]
}

/// (method, path) of every route, for the contract tests.
pub fn route_list() -> Vec<(String, String)> {
    route_table()
        .into_iter()
        .map(|r| (r.method.to_string(), r.path.to_string()))
        .collect()
}

/// The application: routes, limits, authentication and metrics.
pub fn router(state: AppState) -> Router {
    let mut router = Router::new();
    for r in route_table() {
        router = router.route(r.path, r.handler);
    }
    router
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(state.limits.max_body_bytes))
        .layer(from_fn_with_state(state.clone(), auth::require_token))
        .layer(from_fn_with_state(state.metrics.clone(), metrics::track))
        .layer(axum::middleware::from_fn(request::identify))
        .with_state(state)
}

async fn modes(State(state): State<AppState>, Body(body): Body) -> Result<Response, Problem> {
    let answer = state
        .compute
        .run_request(body, state.limits.clone(), PreparedModes::compute_with)
        .await?;
    Ok(Json(answer).into_response())
}

#[derive(Deserialize)]
pub(crate) struct FormatQuery {
    pub format: Option<String>,
}

/// SVG if `?format=svg`, or if `Accept` names `image/svg+xml` and no format
/// is given. Only `image/svg+xml` in `Accept` is read: other media types
/// (`text/plain`) are left for answers still to come, and give JSON today.
pub(crate) fn wants_svg(headers: &HeaderMap, uri: &Uri) -> Result<bool, Problem> {
    let Query(q) = Query::<FormatQuery>::try_from_uri(uri)
        .map_err(|e| Problem::bad_request(format!("query string: {}", e.body_text())))?;
    match q.format.as_deref() {
        Some("svg") => Ok(true),
        Some("json") => Ok(false),
        Some(other) => Err(Problem::bad_request(format!(
            "format must be \"json\" or \"svg\", got {other:?}"
        ))),
        None => Ok(headers
            .get_all(header::ACCEPT)
            .iter()
            .filter_map(|v| v.to_str().ok())
            .any(|v| v.contains("image/svg+xml"))),
    }
}

/// Which picture `POST /v1/response` draws when an SVG is asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ResponsePlot {
    /// Worst strain ratio against wind speed, bare span and with the dampers.
    Strain,
    /// The amplitude envelope along the span and in each end zone.
    Envelope,
}

#[derive(Deserialize)]
struct PlotQuery {
    plot: Option<String>,
}

/// `?plot=strain|envelope` (default strain). Checked whatever the format,
/// so a misspelt plot is a 400 rather than a silent strain plot.
fn chosen_plot(uri: &Uri) -> Result<ResponsePlot, Problem> {
    let Query(q) = Query::<PlotQuery>::try_from_uri(uri)
        .map_err(|e| Problem::bad_request(format!("query string: {}", e.body_text())))?;
    match q.plot.as_deref() {
        None | Some("strain") => Ok(ResponsePlot::Strain),
        Some("envelope") => Ok(ResponsePlot::Envelope),
        Some(other) => Err(Problem::bad_request(format!(
            "plot must be \"strain\" or \"envelope\", got {other:?}"
        ))),
    }
}

/// The response's text summary if `?format=text`, or if `Accept` names
/// `text/plain` and no format is given (before `image/svg+xml`). Asked by
/// the routes with a text form (`/v1/response`, a job), so its 400 names
/// the three formats; `json` and `svg` are left to [`wants_svg`].
pub(crate) fn wants_text(headers: &HeaderMap, uri: &Uri) -> Result<bool, Problem> {
    let Query(q) = Query::<FormatQuery>::try_from_uri(uri)
        .map_err(|e| Problem::bad_request(format!("query string: {}", e.body_text())))?;
    Ok(match q.format.as_deref() {
        Some("text") => true,
        Some("json" | "svg") => false,
        Some(other) => {
            return Err(Problem::bad_request(format!(
                "format must be \"json\", \"svg\" or \"text\", got {other:?}"
            )))
        }
        None => headers
            .get_all(header::ACCEPT)
            .iter()
            .filter_map(|v| v.to_str().ok())
            .any(|v| v.contains("text/plain")),
    })
}

async fn response(
    State(state): State<AppState>,
    headers: HeaderMap,
    uri: Uri,
    Body(body): Body,
) -> Result<Response, Problem> {
    let text = wants_text(&headers, &uri)?;
    let svg = !text && wants_svg(&headers, &uri)?;
    let plot = chosen_plot(&uri)?;
    let wanted = ResponseOutputs {
        strain_svg: svg && plot == ResponsePlot::Strain,
        envelope_svg: svg && plot == ResponsePlot::Envelope,
    };
    let run = state
        .compute
        .run_request(
            body,
            state.limits.clone(),
            move |prepared: PreparedResponse, cancel| prepared.compute_with(wanted, cancel),
        )
        .await?;
    if text {
        return Ok(text_response(operations::text::response_text(run.answer())));
    }
    let picture = match plot {
        ResponsePlot::Strain => run.strain_svg(),
        ResponsePlot::Envelope => run.envelope_svg(),
    };
    match picture {
        Some(picture) => Ok(svg_response(picture)),
        None => Ok(Json(run.into_answer()).into_response()),
    }
}

/// A text rendering as a `text/plain` answer.
pub(crate) fn text_response(text: String) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; charset=utf-8"),
        )],
        text,
    )
        .into_response()
}

/// An SVG document as an `image/svg+xml` answer.
pub(crate) fn svg_response(picture: String) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("image/svg+xml"),
        )],
        picture,
    )
        .into_response()
}

async fn impedance(
    State(state): State<AppState>,
    headers: HeaderMap,
    uri: Uri,
    Body(body): Body,
) -> Result<Response, Problem> {
    let svg = wants_svg(&headers, &uri)?;
    let answer = state
        .compute
        .run_request(body, state.limits.clone(), PreparedImpedance::compute_with)
        .await?;
    if svg {
        let picture = operations::impedance_svg(&answer);
        Ok(svg_response(picture))
    } else {
        Ok(Json(answer).into_response())
    }
}

async fn identify(
    State(state): State<AppState>,
    headers: HeaderMap,
    uri: Uri,
    Body(body): Body,
) -> Result<Response, Problem> {
    let svg = wants_svg(&headers, &uri)?;
    let answer = state
        .compute
        .run_request(body, state.limits.clone(), PreparedIdentify::compute_with)
        .await?;
    if svg {
        Ok(svg_response(operations::identify_svg(&answer)))
    } else {
        Ok(Json(answer).into_response())
    }
}

/// Every conductor, built-in and user, each with its `origin`.
async fn conductors() -> Response {
    Json(catalog_json(CatalogKind::Conductors)).into_response()
}

/// Every damper, built-in and user, each with its `origin`.
async fn dampers() -> Response {
    Json(catalog_json(CatalogKind::Dampers)).into_response()
}

async fn healthz() -> Response {
    Json(serde_json::json!({ "status": "ok" })).into_response()
}

/// Ready when not shutting down and the job store answers.
async fn readyz(State(state): State<AppState>) -> Result<Response, Problem> {
    if !state.ready.load(Ordering::SeqCst) {
        return Err(Problem::unavailable(
            "shutting-down",
            "the server is shutting down",
            5,
        ));
    }
    store_call(&state.jobs.store, |s| s.ping()).await?;
    Ok(Json(serde_json::json!({ "status": "ready" })).into_response())
}

async fn metrics_text(State(state): State<AppState>) -> Response {
    let jobs = match store_call(&state.jobs.store, |s| s.count_by_status()).await {
        Ok(counts) => counts,
        Err(e) => {
            tracing::warn!(error = %e, "metrics: job counts unavailable");
            Vec::new()
        }
    };
    let snapshot = Snapshot {
        jobs,
        queue_depth: state.jobs.queue_depth(),
        queue_capacity: state.jobs.queue_capacity(),
        busy_workers: state.jobs.busy_workers(),
        workers: state.jobs.workers(),
        computations_in_flight: state.compute.in_flight(),
    };
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; version=0.0.4; charset=utf-8"),
        )],
        state.metrics.render(&snapshot),
    )
        .into_response()
}

async fn openapi_doc() -> Result<Response, Problem> {
    let json = openapi::openapi_json().map_err(Problem::internal)?;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        json,
    )
        .into_response())
}

async fn not_found(method: Method, uri: Uri) -> Problem {
    Problem::not_found(format!(
        "no route {method} {}; see /openapi.json",
        uri.path()
    ))
}

async fn method_not_allowed(method: Method, uri: Uri) -> Problem {
    Problem::new(
        StatusCode::METHOD_NOT_ALLOWED,
        "method-not-allowed",
        format!("{} does not accept {method}; see /openapi.json", uri.path()),
    )
}
