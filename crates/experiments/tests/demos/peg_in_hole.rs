//! The peg-in-hole demo (thesis §4.4.2) in a quick run: inference and
//! synthesis quality against the σ-distance of the context.

use crate::support::{QuickRun, run_quick};

#[test]
fn errors_grow_with_the_sigma_distance_of_the_context() {
    let QuickRun {
        metrics: m, json, ..
    } = run_quick("peg-in-hole");
    let t = |s: u32| m[&format!("inference_translation_error_{s}sigma")];
    let a = |s: u32| m[&format!("inference_angle_error_{s}sigma")];
    // Satisfying for likely contexts (the holes are about 8 units apart) …
    assert!(t(1) < 0.5 && a(1) < 0.15, "1σ: {} / {}", t(1), a(1));
    // … and degrading as the likelihood decreases (Fig. 4.13).
    assert!(t(1) < t(2) && t(2) < t(3), "{} {} {}", t(1), t(2), t(3));
    // Synthesis conflicts with the hole axes more as the context is less
    // likely (Fig. 4.11c) …
    let levels = json["details"]["levels"].as_array().unwrap();
    let dev = |i: usize| levels[i]["axis_deviation"].as_f64().unwrap();
    assert!(dev(0) < dev(2), "{} vs {}", dev(0), dev(2));
    // … while staying inside the hole walls (half-width 0.35) for this seed,
    // and the discrete constraints of §6.2.1 do not pull it further off (for
    // other seeds they can; see the module documentation).
    let plain = m["axis_deviation_3sigma"];
    let hard = m["axis_deviation_3sigma_constrained"];
    assert!(plain < 0.35, "{plain}");
    assert!(hard <= plain + 1e-6, "{hard} vs {plain}");
    // The demonstrated contexts lie within a few σ of their mean.
    for s in json["details"]["demonstration_sigma_distances"]
        .as_array()
        .unwrap()
    {
        assert!(s.as_f64().unwrap() < 3.5, "{s}");
    }
}
