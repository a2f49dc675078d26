//! The resolved physical model: what the finite element and aeolian layers
//! compute on. Everything here is validated, in SI units, with no catalogue
//! ids and no optional fields the mechanics needs. `input` builds it from a
//! user's case (with the catalogue's records); the physics never sees JSON.
//!
//! - [`placement`]: where a damper sits and which way its arms point, the one
//!   rule the input layer and the optimiser both place dampers by.
//! - [`standards`]: every fixed constant (published values and the product's
//!   numerical defaults), each once, with its source.

pub mod placement;
pub mod standards;

/// Boundary condition at a span end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Support {
    /// Suspension clamp: w = θ = 0.
    Clamped,
    /// w = 0, free rotation.
    Pinned,
}

/// Span end, as named in the case (x = 0 is end A, x = L is end B).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum End {
    A,
    B,
}

/// Conductor properties the mechanics and the strain model need.
#[derive(Debug, Clone, PartialEq)]
pub struct Conductor {
    pub mass_kg_m: f64,
    /// Minimum bending stiffness, used for dynamics and strain (docs/physics.md §2).
    pub ei_min_nm2: f64,
    /// Outer diameter; only the wind and strain layers need it.
    pub diameter_m: Option<f64>,
}

/// One messenger arm with its counterweight.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Arm {
    pub name: String,
    pub length_m: f64,
    pub ei_nm2: f64,
    pub mass_kg_m: f64,
    /// Hysteretic loss factor η of the messenger (complex EI(1 + iη)).
    pub loss_factor: f64,
    pub counterweight_kg: f64,
    /// Counterweight rotary inertia about its own centre of gravity.
    pub inertia_kg_m2: f64,
    /// Centre of gravity of the counterweight, back from the messenger tip toward the clamp.
    pub cg_offset_m: f64,
}

/// A Stockbridge damper: a rigid clamp of height h and two messenger arms.
/// Serialised as a damper record without its id (a case names a catalogue
/// damper by id instead).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Damper {
    #[serde(skip)]
    pub id: Option<String>,
    /// Messenger axis below the conductor axis.
    pub clamp_height_m: f64,
    pub clamp_mass_kg: f64,
    pub clamp_inertia_kg_m2: f64,
    pub arms: [Arm; 2],
}

/// A damper placed on a span.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedDamper {
    pub damper: Damper,
    /// Clamp position measured from end A.
    pub x_m: f64,
    /// Direction of each arm along the span: +1 points toward +x, −1 toward −x
    /// (s_j of docs/physics.md §3). The two entries are opposite.
    pub arm_sign: [f64; 2],
}

/// A span ready for the finite element model.
#[derive(Debug, Clone, PartialEq)]
pub struct Span {
    pub length_m: f64,
    /// Horizontal tension, uniform along the span.
    pub tension_n: f64,
    /// Supports at end A and end B.
    pub supports: [Support; 2],
    pub conductor: Conductor,
    /// Dampers sorted by `x_m`.
    pub dampers: Vec<PlacedDamper>,
}
