//! The rules of a parsed problem file: [`validate_problem`] checks the physics and the
//! structure; the first error wins and names the path, the value found (as JSON text) and
//! what is allowed. Parsing (with JSON-path recovery) is in `parse`. The rules by part of
//! the file: `plant` (the plant kinds), `designs` (simulation, designs, objectives, exports),
//! `studies` (robustness, frontier, baselines, the binding's factors); here the order they run
//! in, the limits, the name.

mod designs;
mod plant;
mod studies;

use super::{Problem, Smoothness};
pub use designs::validate_sampling;
use designs::{validate_designs, validate_exports, validate_simulation};
use plant::validate_plant;
pub use studies::validate_factors;
use studies::{hoist_lengths, validate_baselines, validate_frontier, validate_robustness};

use super::checks::*;

/// Longest `name` (it becomes a file stem).
const MAX_NAME_LEN: usize = 100;
/// Longest design label.
const MAX_LABEL_LEN: usize = 64;

/// Physical and structural validation; the first error wins.
///
/// ```
/// let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/problems/paper-table3.json")).unwrap();
/// let problem = psc::internals::problem::load_problem(&text).unwrap();
/// let mut p = problem.into_inner();
/// assert!(psc::internals::problem::validate_problem(&p).is_ok());
/// // A PSC cruises at v_f: v_f²/a_max = 0.3²/0.9 = 0.1 m must fit in the move.
/// p.limits.distance = 0.09;
/// let e = psc::internals::problem::validate_problem(&p).unwrap_err();
/// assert_eq!((e.path.as_str(), e.value.as_str()), ("limits.max_velocity", "0.3"));
/// ```
pub fn validate_problem(p: &Problem) -> Check {
    validate_name(&p.name)?;
    let plant = validate_plant(&p.plant)?;
    positive("limits.distance", p.limits.distance)?;
    positive("limits.max_velocity", p.limits.max_velocity)?;
    positive("limits.max_acceleration", p.limits.max_acceleration)?;
    let l = &p.limits;
    let reach = l.max_velocity * l.max_velocity / l.max_acceleration;
    if !(reach.is_finite() && reach <= l.distance) {
        let allowed = format!(
            "v_f²/a_max = {} m exceeds limits.distance = {} m: no acceleration stage reaches v_f within the move (a PSC cruises at v_f, so τ ≥ v_f/a_max, and the two stages cover v_f τ ≤ d, so τ ≤ d/v_f)",
            num(reach),
            num(l.distance)
        );
        return fail("limits.max_velocity", num(l.max_velocity), allowed);
    }
    validate_max_jerk(p)?;
    let dt = validate_simulation(&p.simulation, &plant)?;
    check_opt("check.max_vib_pct", p.check.max_vib_pct, POSITIVE)?;
    check_opt(
        "check.max_linear_residual",
        p.check.max_linear_residual,
        POSITIVE,
    )?;
    validate_designs(&p.designs, &plant, dt)?;
    validate_exports(p)?;
    if let Some(r) = &p.robustness {
        validate_robustness(r, &plant, hoist_lengths(&p.plant))?;
    }
    if let Some(f) = &p.frontier {
        validate_frontier(p, f, dt)?;
    }
    validate_baselines(&p.baselines, plant.coordinates)
}

/// `limits.max_jerk` / (a_max²/v_f): the jerk of a ramp to a_max in the shortest stage
/// τ = v_f/a_max is the scale (2.7 m/s³ for the paper's limits).
const JERK_RATIO: Interval = interval(1e-6, true, 1e6, true);

/// `limits.max_jerk`: positive, within [`JERK_RATIO`] of a_max²/v_f, and only where no design
/// is unsmooth (an unsmooth ü steps at its stage ends, where the jerk is unbounded).
fn validate_max_jerk(p: &Problem) -> Check {
    let l = &p.limits;
    let Some(j) = l.max_jerk else {
        return Ok(());
    };
    let path = "limits.max_jerk";
    positive(path, j)?;
    let scale = l.max_acceleration * l.max_acceleration / l.max_velocity;
    ratio(path, j, scale, "(a_max²/v_f)", JERK_RATIO)?;
    let unsmooth = p
        .designs
        .iter()
        .position(|d| d.smoothness == Smoothness::Unsmooth);
    if let Some(i) = unsmooth {
        let allowed = format!(
            "limits.max_jerk = {} m/s³ cannot hold for the unsmooth design {}: its ü steps at the stage ends, where the jerk is unbounded (use \"semismooth\" or \"smooth\", or drop limits.max_jerk)",
            num(j),
            json(&p.designs[i].label)
        );
        return fail(
            format!("designs[{i}].smoothness"),
            json("unsmooth"),
            allowed,
        );
    }
    Ok(())
}

fn validate_name(name: &str) -> Check {
    let bad = |allowed: &str| {
        fail(
            "name",
            json(name),
            format!("{allowed} (it becomes the output file stem)"),
        )
    };
    if name.is_empty() {
        return bad("must not be empty");
    }
    if name.chars().count() > MAX_NAME_LEN {
        return bad(&format!("must be at most {MAX_NAME_LEN} characters"));
    }
    if !name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-'))
    {
        return bad("must use only the characters A-Z a-z 0-9 . _ -");
    }
    if name.starts_with('.') {
        return bad("must not start with '.'");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::problem::{ObjectiveSpec, PlantSpec, SimulationSpec, TauSpec, load_problem};

    const PAPER: &str = r#"{ "name": "paper-table3",
  "plant": { "kind": "suspended_tank", "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
             "liquid": {"depth": 0.025, "density": 1000.0, "damping_ratio": 0.0}, "cable_length": 0.3, "gravity": 9.81, "modes": 1 },
  "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
  "simulation": {"modes": 1, "dt": 0.01},
  "designs": [ {"label": "unsmooth", "smoothness": "unsmooth", "tau": "min"},
               {"label": "semismooth", "smoothness": "semismooth", "tau": 1.23},
               {"label": "smooth", "smoothness": "smooth", "tau": "min", "tau_grid": 0.01, "scan": true} ] }"#;

    fn paper() -> Problem {
        load_problem(PAPER)
            .expect("the paper problem is valid")
            .into_inner()
    }

    fn error_of(p: &Problem) -> String {
        validate_problem(p)
            .expect_err("should be rejected")
            .to_string()
    }

    fn modal() -> Problem {
        let mut p = paper();
        p.plant = PlantSpec::Modal {
            frequencies: vec![2.0, 5.0],
            damping_ratios: None,
            participation: None,
        };
        p.simulation = SimulationSpec::default();
        p
    }

    #[test]
    fn paper_problem_loads() {
        let p = paper();
        assert_eq!(p.name, "paper-table3");
        assert_eq!(p.designs.len(), 3);
        assert_eq!(p.designs[1].tau, TauSpec::Seconds(1.23));
        assert!(p.designs[2].scan);
    }

    #[test]
    fn depth_above_height() {
        let mut p = paper();
        if let PlantSpec::SuspendedTank { liquid, .. } = &mut p.plant {
            liquid.depth = 0.6;
        }
        assert_eq!(
            error_of(&p),
            "plant.liquid.depth = 0.6: must be > 0 and < plant.container.height (0.5)"
        );
    }

    #[test]
    fn non_finite_numbers() {
        let mut p = paper();
        p.limits.distance = f64::NAN;
        assert_eq!(
            error_of(&p),
            "limits.distance = NaN: must be a finite number"
        );
        let mut p = paper();
        p.simulation.rtol = Some(f64::INFINITY);
        assert_eq!(
            error_of(&p),
            "simulation.rtol = inf: must be a finite number"
        );
    }

    #[test]
    fn duplicate_labels_and_baselines() {
        let mut p = paper();
        p.designs[2].label = "unsmooth".into();
        assert_eq!(
            error_of(&p),
            "designs[2].label = \"unsmooth\": duplicates designs[0].label"
        );
        let mut p = paper();
        p.baselines = vec!["zv".into(), "ei".into(), "zv".into()];
        assert_eq!(
            error_of(&p),
            "baselines[2] = \"zv\": duplicates baselines[0]"
        );
    }

    #[test]
    fn objectives_need_free_coefficients() {
        let mut p = paper();
        p.designs[0].objective = Some(ObjectiveSpec::Fictitious {
            delta: 0.1,
            modes: None,
            v_tol: 0.0,
        });
        assert!(error_of(&p).starts_with(
            "designs[0].extra_degrees = 0: objective `fictitious` needs extra_degrees ≥ 1"
        ));
        p.designs[0].extra_degrees = 2;
        assert!(validate_problem(&p).is_ok());
        p.designs[0].objective = Some(ObjectiveSpec::Energy { measure: None });
        p.designs[0].extra_degrees = 0;
        assert!(validate_problem(&p).is_ok());
    }

    #[test]
    fn modal_plant_rules() {
        let p = modal();
        assert!(validate_problem(&p).is_ok());
        let mut q = modal();
        q.simulation.modes = Some(2);
        assert!(
            error_of(&q)
                .starts_with("simulation.modes = 2: only allowed for a suspended_tank plant")
        );
        let mut q = modal();
        q.plant = PlantSpec::Modal {
            frequencies: vec![2.0, 5.0],
            damping_ratios: None,
            participation: Some(vec![0.0, 0.0]),
        };
        assert!(error_of(&q).starts_with("plant.participation = [0.0,0.0]: must not be all zero"));
    }

    #[test]
    fn matrices_need_spd() {
        let mut p = modal();
        let spd = vec![vec![2.0, -1.0], vec![-1.0, 2.0]];
        p.plant = PlantSpec::Matrices {
            m: spd.clone(),
            c: None,
            k: spd.clone(),
            b: vec![1.0, 0.0],
        };
        assert!(validate_problem(&p).is_ok());
        p.plant = PlantSpec::Matrices {
            m: spd.clone(),
            c: None,
            k: vec![vec![1.0, 1.0], vec![1.0, 1.0]],
            b: vec![1.0, 0.0],
        };
        assert!(error_of(&p).starts_with("plant.K: must be positive definite"));
        p.plant = PlantSpec::Matrices {
            m: vec![vec![2.0, 0.5], vec![0.0, 2.0]],
            c: None,
            k: spd,
            b: vec![1.0, 0.0],
        };
        assert!(error_of(&p).starts_with("plant.M[0][1] = 0.5: must equal plant.M[1][0] (0)"));
    }

    #[test]
    fn parse_errors_name_paths() {
        let nested = PAPER.replace(
            "\"damping_ratio\": 0.0}",
            "\"damping_ratio\": 0.0, \"foo\": 1}",
        );
        let e = load_problem(&nested).unwrap_err().to_string();
        assert!(
            e.starts_with("plant.liquid.foo: unknown field `foo`, expected one of"),
            "{e}"
        );
        let e = load_problem(&PAPER.replace("\"depth\": 0.025", "\"depth\": \"deep\""))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "plant.liquid.depth = \"deep\": invalid type: string \"deep\", expected a number"
            ),
            "{e}"
        );
        let e = load_problem(&PAPER.replace("\"tau\": 1.23", "\"tau\": \"max\""))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(
                "designs[1].tau = \"max\": must be a number of seconds (a fixed τ), \"min\""
            ) && e.contains("\"exact_min\"")
                && e.contains("width_target"),
            "{e}"
        );
        let e = load_problem("{\"name\": ").unwrap_err().to_string();
        assert!(e.contains("line 1 column"), "{e}");
        let e = load_problem("[]").unwrap_err().to_string();
        assert_eq!(
            e,
            "(root): must be a JSON object (the problem), found an array"
        );
    }
}
