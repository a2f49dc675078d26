//! Input layer robustness: whatever JSON arrives (arbitrary value trees,
//! valid cases with numbers replaced by negatives, zeros or huge values,
//! fields dropped), parsing and resolution never panic, valid JSON is never
//! called malformed, and every refusal names non-empty field paths. What
//! does resolve satisfies the model's invariants.

use proptest::prelude::*;
use serde_json::{json, Map, Value};
use stockbridge::input::{
    parse_case, parse_impedance_cli, parse_impedance_request, resolve_case, InputError,
    SelfDampingInput,
};

/// Words the case uses, so random trees often reach deep into the schema.
const WORDS: &[&str] = &[
    "conductor",
    "span",
    "length_m",
    "tension",
    "newtons",
    "rts_percent",
    "h_over_w_m",
    "supports",
    "dampers",
    "damper",
    "end",
    "distance_m",
    "outer_arm",
    "wind",
    "speed_m_s",
    "strouhal",
    "power_curve",
    "self_damping",
    "law",
    "limit",
    "strain_pp_ue",
    "at",
    "modes",
    "count",
    "from_hz",
    "to_hz",
    "mesh",
    "arms",
    "name",
    "mass_kg_m",
    "ei_min_nm2",
    "acsr-240-40",
    "barbieri-test-cable",
    "thesis-4r",
    "rte-z5",
    "A",
    "B",
    "left",
    "right",
    "clamped",
    "pinned",
    "cigre",
    "epri",
    "suspension",
    "kraus-hagedorn-1991",
    "rawlins-1983",
];

fn word() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::sample::select(WORDS).prop_map(str::to_string),
        1 => "[a-z_]{0,6}",
    ]
}

fn number() -> impl Strategy<Value = Value> {
    prop_oneof![
        any::<f64>().prop_filter_map("finite", |f| serde_json::Number::from_f64(f)
            .map(Value::Number)),
        any::<i64>().prop_map(|i| json!(i)),
        prop::sample::select(vec![
            0.0, -0.0, -1.0, 1.0, 0.5, 372.0, 1e308, -1e308, 5e-324, 100.0
        ])
        .prop_map(|f| json!(f)),
    ]
}

/// Arbitrary JSON value trees.
fn arb_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        number(),
        word().prop_map(Value::String),
    ];
    leaf.prop_recursive(5, 96, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::vec((word(), inner), 0..8)
                .prop_map(|kv| Value::Object(kv.into_iter().collect::<Map<_, _>>())),
        ]
    })
}

/// A valid case touching most of the schema.
fn template() -> Value {
    json!({
        "conductor": {"id": "mine", "diameter_m": 0.0219, "mass_kg_m": 0.987, "ei_min_nm2": 16.0,
            "ei_max_nm2": 1500.0, "rts_n": 86400, "outer_strand_diameter_m": 0.003439,
            "outer_strand_modulus_pa": 6.9e10, "aluminium_layers": 2,
            "slip_curvature_alpha_per_m": 0.14},
        "span": {"length_m": 372, "tension": {"rts_percent": 20}, "supports": {"a": "clamped", "b": "pinned"}},
        "dampers": [
            {"damper": "thesis-4r", "end": "A", "distance_m": 1.1, "outer_arm": "left"},
            {"damper": {"clamp_height_m": null, "clamp_mass_kg": 0.5, "clamp_inertia_kg_m2": 0.001,
                "arms": [
                    {"name": "a", "length_m": 0.12, "ei_nm2": 5.0, "mass_kg_m": 0.8, "loss_factor": 0.1,
                     "counterweight_kg": 0.9, "inertia_kg_m2": 0.002, "cg_offset_m": 0.01},
                    {"name": "b", "length_m": 0.18, "ei_nm2": 5.0, "mass_kg_m": 0.8, "loss_factor": null,
                     "counterweight_kg": 1.8, "inertia_kg_m2": 0.004, "cg_offset_m": 0.02}]},
             "end": "B", "distance_m": 2.0},
            {"damper": "rte-sdm", "end": "A", "distance_m": 3.0}
        ],
        "wind": {"speed_m_s": [1, 7], "strouhal": 0.185, "turbulence_intensity": 0.05, "power_curve": "pon-1989"},
        "self_damping": {"law": "tompkins-1956", "k": 2.0, "n": 2.0},
        "limit": {"strain_pp_ue": 150, "at": ["suspension", "damper"]},
        "modes": {"from_hz": 1, "to_hz": 30},
        "mesh": {"elements_per_half_wave": 12, "max_element_m": 0.5, "top_frequency_hz": 60, "messenger_elements": 4}
    })
}

#[derive(Debug, Clone)]
enum Seg {
    Key(String),
    Index(usize),
}

fn paths(v: &Value, prefix: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
    out.push(prefix.clone());
    match v {
        Value::Object(m) => {
            for (k, child) in m {
                prefix.push(Seg::Key(k.clone()));
                paths(child, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate() {
                prefix.push(Seg::Index(i));
                paths(child, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

/// Placeholder turned into a number no f64 holds, after serialisation.
const HUGE: &str = "__out_of_range__";

#[derive(Debug, Clone)]
enum Mutation {
    Set(Value),
    Scale(f64),
    Negate,
    Drop,
    OutOfRange,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        2 => prop::sample::select(vec![
            json!(0), json!(-1), json!(-0.0), json!(1e308), json!(-1e308), json!(5e-324),
            json!(1e-9), json!(1e9), json!(null), json!("x"), json!([]), json!({}), json!(true)
        ]).prop_map(Mutation::Set),
        1 => prop::sample::select(vec![-1.0, 0.0, 0.5, 2.0, 1e6, 1e-6]).prop_map(Mutation::Scale),
        1 => Just(Mutation::Negate),
        2 => Just(Mutation::Drop),
        1 => Just(Mutation::OutOfRange),
        1 => arb_json().prop_map(Mutation::Set),
    ]
}

/// Only number-for-number changes, so most cases get past parsing and
/// exercise the physical checks.
fn numeric_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        prop::sample::select(vec![
            json!(0),
            json!(-1),
            json!(-0.0),
            json!(1e308),
            json!(-1e308),
            json!(5e-324),
            json!(1e-9),
            json!(1e9),
            json!(0.15),
            json!(371.9)
        ])
        .prop_map(Mutation::Set),
        prop::sample::select(vec![-1.0, 0.0, 0.5, 2.0, 1e6, 1e-6]).prop_map(Mutation::Scale),
        Just(Mutation::Negate),
    ]
}

fn get<'a>(root: &'a Value, path: &[Seg]) -> Option<&'a Value> {
    path.iter().try_fold(root, |v, seg| match (seg, v) {
        (Seg::Key(k), Value::Object(o)) => o.get(k),
        (Seg::Index(i), Value::Array(a)) => a.get(*i),
        _ => None,
    })
}

fn apply(root: &mut Value, path: &[Seg], m: &Mutation) {
    let Some((last, parent_path)) = path.split_last() else {
        if let Mutation::Set(v) = m {
            *root = v.clone();
        }
        return;
    };
    let mut parent = &mut *root;
    for seg in parent_path {
        let next = match (seg, parent) {
            (Seg::Key(k), Value::Object(o)) => o.get_mut(k),
            (Seg::Index(i), Value::Array(a)) => a.get_mut(*i),
            _ => None,
        };
        match next {
            Some(n) => parent = n,
            None => return, // an earlier mutation removed it
        }
    }
    if let Mutation::Drop = m {
        match (last, parent) {
            (Seg::Key(k), Value::Object(o)) => {
                o.remove(k);
            }
            (Seg::Index(i), Value::Array(a)) if *i < a.len() => {
                a.remove(*i);
            }
            _ => {}
        }
        return;
    }
    let target = match (last, parent) {
        (Seg::Key(k), Value::Object(o)) => o.get_mut(k),
        (Seg::Index(i), Value::Array(a)) => a.get_mut(*i),
        _ => None,
    };
    let Some(target) = target else { return };
    match m {
        Mutation::Set(v) => *target = v.clone(),
        Mutation::Scale(s) => {
            if let Some(x) = target.as_f64() {
                if let Some(n) = serde_json::Number::from_f64(x * s) {
                    *target = Value::Number(n);
                }
            }
        }
        Mutation::Negate => {
            if let Some(x) = target.as_f64() {
                *target = json!(-x);
            }
        }
        Mutation::OutOfRange => *target = json!(HUGE),
        Mutation::Drop => {}
    }
}

/// Parse and resolve; check the contract on whatever comes out.
fn check(text: &str, valid_json: bool) {
    let result = parse_case(text).and_then(|c| resolve_case(&c));
    match result {
        Ok(r) => {
            let s = &r.span;
            assert!(s.length_m.is_finite() && s.length_m > 0.0);
            assert!(s.tension_n.is_finite() && s.tension_n >= 0.0);
            assert!(s.conductor.mass_kg_m > 0.0 && s.conductor.ei_min_nm2 > 0.0);
            assert_eq!(r.damper_case_indices.len(), s.dampers.len());
            for w in s.dampers.windows(2) {
                assert!(w[0].x_m < w[1].x_m);
            }
            let [lo, hi] = r.wind.speed_m_s;
            assert!(lo > 0.0 && lo < hi && hi.is_finite());
            assert!(r.wind.strouhal > 0.0 && r.wind.strouhal < 1.0);
            if let SelfDampingInput::PowerLaw {
                k: Some(k),
                l,
                m,
                n,
                ..
            } = r.self_damping
            {
                assert!(k.is_finite() && k > 0.0);
                assert!(l.is_finite() && m.is_finite() && n.is_finite());
            }
            for d in &s.dampers {
                assert!(d.x_m > 0.0 && d.x_m < s.length_m);
                assert_eq!(d.arm_sign[0], -d.arm_sign[1]);
                assert!(d.arm_sign[0].abs() == 1.0);
            }
        }
        Err(InputError::Malformed(m)) => {
            assert!(!valid_json, "valid JSON called malformed: {m}\n{text}");
        }
        Err(InputError::Invalid(errors)) => {
            assert!(!errors.is_empty());
            for e in &errors {
                assert!(!e.path.is_empty(), "empty path in {errors:?} for {text}");
                assert!(!e.reason.is_empty());
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 1024,
        // Leave no regression files in the source tree.
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn arbitrary_json_never_panics(v in arb_json()) {
        check(&v.to_string(), true);
        let body = json!({"conductor": v.clone(), "span": v.clone(), "dampers": [v.clone()], "wind": v.clone()});
        check(&body.to_string(), true);
    }

    #[test]
    fn arbitrary_case_fields_never_panic(
        fields in prop::collection::vec((prop::sample::select(WORDS), arb_json()), 0..10)
    ) {
        let mut case = template();
        for (k, v) in fields {
            case[k] = v;
        }
        check(&case.to_string(), true);
    }

    #[test]
    fn mutated_valid_case_never_panics(
        picks in prop::collection::vec((any::<prop::sample::Index>(), mutation()), 1..5)
    ) {
        let mut case = template();
        let mut all = Vec::new();
        paths(&case, &mut Vec::new(), &mut all);
        for (pick, m) in &picks {
            let path = pick.get(&all).clone();
            apply(&mut case, &path, m);
        }
        let text = case.to_string().replace(&format!("\"{HUGE}\""), "1e999");
        check(&text, true);
    }

    #[test]
    fn numeric_mutations_of_a_valid_case_never_panic(
        picks in prop::collection::vec((any::<prop::sample::Index>(), numeric_mutation()), 1..4)
    ) {
        let mut case = template();
        let mut all = Vec::new();
        paths(&case, &mut Vec::new(), &mut all);
        let numbers: Vec<_> = all.into_iter().filter(|p| get(&case, p).is_some_and(Value::is_number)).collect();
        for (pick, m) in &picks {
            let path = pick.get(&numbers).clone();
            apply(&mut case, &path, m);
        }
        check(&case.to_string(), true);
    }

    #[test]
    fn arbitrary_text_never_panics(text in ".{0,200}") {
        check(&text, false);
        let _ = parse_impedance_cli(&text);
        let _ = parse_impedance_request(&text);
    }

    #[test]
    fn impedance_inputs_never_panic(v in arb_json()) {
        for text in [v.to_string(), json!({"damper": v.clone(), "from_hz": v.clone()}).to_string()] {
            for r in [parse_impedance_request(&text), parse_impedance_cli(&text)] {
                match r {
                    Ok(req) => {
                        prop_assert!(req.from_hz > 0.0 && req.from_hz < req.to_hz);
                        prop_assert!((2..=10_000).contains(&req.points));
                    }
                    Err(InputError::Invalid(e)) => {
                        prop_assert!(!e.is_empty());
                        prop_assert!(e.iter().all(|e| !e.path.is_empty()));
                    }
                    Err(InputError::Malformed(_)) => {}
                }
            }
        }
    }
}

#[test]
fn template_resolves() {
    let r = resolve_case(&parse_case(&template().to_string()).unwrap()).unwrap();
    assert_eq!(r.span.dampers.len(), 3);
}
