//! The input layer: the user's JSON request, validation with field paths,
//! defaults and assumptions, and resolution into what the computation needs
//! (the model, the energy balance's settings, the optimisation problem).
//!
//! It is the only layer that sees JSON paths. Parsing ([`parse_case`]) fails
//! on structure and JSON types with the path of the first bad field;
//! resolution ([`resolve_case`], [`load_response`], [`load_optimisation`])
//! then checks the physics of every field and reports all problems at once.
//! Every default it fills in is written to the assumptions, so a result
//! always says what it assumed.
//!
//! - [`case`]: serde types of the case (docs/interfaces.md "The case").
//! - [`error`]: [`InputError`] (malformed vs invalid), [`FieldError`].
//! - `resolver`: the context every step records problems and assumptions in.
//! - `conductor`, `damper`, `settings`, `balance_settings`, `search`,
//!   `resolve`: checks and resolution, one part of a request each.
//! - `impedance`: the damper impedance request, HTTP and CLI forms.
//! - `identify`: the identify request (a measured curve and what it cannot tell).
//! - `measured`: a damper given by its measured IEC 61897 curve.
//! - `ranges`: the physical range of every number, one constant each.
//! - `user_catalogue`: user catalogue files checked entry by entry, with
//!   their file and path, and installed into the catalogue.
//! - [`units`]: US customary fields (`"units": "us"`) turned into SI before
//!   the case is typed, and errors moved back onto the user's field names.

mod balance_settings;
pub mod case;
mod conductor;
mod damper;
pub mod error;
mod identify;
mod impedance;
pub mod line;
pub mod line_csv;
pub(crate) mod measured;
mod ranges;
mod resolve;
mod resolver;
mod search;
mod settings;
pub mod units;
mod user_catalogue;

pub(crate) use case::{Case, ResponseDetail, ResponseModel};
pub use case::{ModesRequest, Tension};
pub use error::{FieldError, InputError};
pub use identify::{parse_identify_request, IdentifyRequest};
pub use impedance::{parse_impedance_cli, parse_impedance_request, ImpedanceRequest};
pub(crate) use resolve::{
    load_optimisation, load_response, refuse_measured, OptimisationCase, ResponseCase,
};
pub use resolve::{resolve_case, ResolvedCase};
pub(crate) use search::MAX_PER_END;
pub(crate) use settings::LimitInput;
pub use settings::{LimitKind, SelfDampingInput};
pub use user_catalogue::{
    check_user_catalogues, install_user_catalogues, CatalogueError, CatalogueProblem, Installed,
};

/// Parse a case. Text that is not JSON is [`InputError::Malformed`]; JSON
/// that does not fit the case schema is [`InputError::Invalid`] with the
/// path of the offending field (`span.length_m: invalid type: string "x",
/// expected f64`).
///
/// A case with `"units": "us"` is converted to SI first ([`units`]): the
/// [`Case`] holds SI numbers only, and keeps the conversions to echo them
/// and to name the user's fields in later errors.
pub fn parse_case(json: &str) -> Result<Case, InputError> {
    let mut value = error::parse_value(json)?;
    if !value.is_object() {
        return Err(InputError::Invalid(vec![FieldError::new(
            error::ROOT_PATH,
            format!("a case is a JSON object, got {}", error::kind_of(&value)),
        )]));
    }
    let conversions = units::to_si(&mut value)?;
    let mut case: Case = error::from_value(value).map_err(|e| conversions.rename(e))?;
    case.units = conversions;
    Ok(case)
}

/// [`parse_case`] then [`resolve_case`].
pub fn load_case(json: &str) -> Result<ResolvedCase, InputError> {
    resolve_case(&parse_case(json)?)
}
