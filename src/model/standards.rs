//! Every fixed number the product relies on, once, with where it comes from:
//! published constants (standards, guides, papers) and the numerical defaults
//! the product chose and validated. Layers import them from here; none
//! redefines one under another name (docs/physics.md §5, §8, §9).

// ----- Published constants -----

/// Distance from a clamp's last point of contact at which the bending
/// amplitude y_b is read: 89 mm (IEEE 1966 committee report, 3.5 in).
pub const BENDING_POINT_M: f64 = 0.089;

/// Strain limit of the IEEE guideline, peak-to-peak at 89 mm, in µε; the
/// default limit (many utilities use 200).
pub(crate) const IEEE_STRAIN_LIMIT_PP_UE: f64 = 150.0;

/// EPRI endurance limit of multi-layer ACSR, zero-to-peak Poffenberger–Swart
/// stress (EPRI Transmission Line Reference Book, "Orange Book").
pub(crate) const EPRI_ENDURANCE_MULTI_LAYER_ZP_PA: f64 = 8.5e6;

/// EPRI endurance limit of a single aluminium layer, zero-to-peak.
pub(crate) const EPRI_ENDURANCE_SINGLE_LAYER_ZP_PA: f64 = 22.5e6;

/// Young's modulus of the aluminium outer strands when the conductor record
/// gives none (EN 50182 / IEC 61089 value for hard-drawn aluminium).
pub(crate) const ALUMINIUM_MODULUS_PA: f64 = 69e9;

/// Strouhal number of a stranded conductor (CIGRE TB 273; the thesis uses 0.2).
pub(crate) const DEFAULT_STROUHAL: f64 = 0.185;

/// The aeolian band of wind speeds, m/s (CIGRE TB 273, IEEE guide).
pub(crate) const AEOLIAN_WIND_SPEED_M_S: [f64; 2] = [1.0, 7.0];

/// Standard gravity (CGPM 1901), used by the H/w tension form.
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

// ----- Numerical defaults of this product (validated in tests/) -----

/// Conductor elements per half wave at the top frequency (the mesh
/// convergence test shows 9.7e-8 relative change against 20).
pub(crate) const ELEMENTS_PER_HALF_WAVE: usize = 10;

/// Hermite elements per messenger arm in span models (1.2e-8 against 8).
pub(crate) const MESSENGER_ELEMENTS: usize = 4;

/// Elements per messenger arm for a damper's own impedance curve, where
/// each arm's internal resonances are the whole answer (converged).
pub(crate) const IMPEDANCE_MESSENGER_ELEMENTS: usize = 8;

/// Frequencies across the band of a reported fast-path response (and the
/// default `response.points`).
pub(crate) const REPORT_BAND_POINTS: usize = 120;

/// Frequencies across the band per scenario while the optimiser searches.
pub(crate) const SEARCH_BAND_POINTS: usize = 48;

/// Messenger loss factor when a damper record leaves it null: typical of
/// stranded steel messengers (RTE's PoliMi models use 0.077–0.133).
pub(crate) const DEFAULT_MESSENGER_LOSS_FACTOR: f64 = 0.1;

/// Clamp height (messenger axis below the conductor axis) when null: the
/// thesis value.
pub(crate) const DEFAULT_CLAMP_HEIGHT_M: f64 = 0.05;

/// Clamp rotary inertia when null: neglected, as in the thesis.
pub(crate) const DEFAULT_CLAMP_INERTIA_KG_M2: f64 = 0.0;
