//! The HTTP service against a real `stockbridge serve` process: the
//! synchronous routes, bearer-token authentication, optimisation and line jobs, the
//! request budget, and the OpenAPI contract. `service_support` starts the
//! servers and speaks HTTP to them. One test binary for the group.

mod service_support;

mod service_api;
mod service_auth;
mod service_budget;
mod service_catalog;
mod service_contract;
mod service_hostile;
mod service_identify;
mod service_jobs;
mod service_lines;
mod service_openapi;
mod service_replicas;
mod service_store;
