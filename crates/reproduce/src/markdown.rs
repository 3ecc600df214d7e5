//! `reproduce`'s report: the acceptance checks, CSV tables and `report.md` (ours beside the paper's).

use std::fmt::Write as _;

use serde_json::{json, Map, Value};

use crate::setup::{paper, Options, BAND, TRAJECTORY_S};
use shareguard::text::significant;

const SOURCES: [&str; 5] = ["s1", "s2", "s3", "s4", "s5"];
const ROBOTS: [&str; 6] = ["t", "s1", "s2", "s3", "s4", "s5"];
const AXES: [&str; 3] = ["x", "y", "z"];

/// One claim of the paper checked on our run.
pub struct Check {
    pub key: &'static str,
    pub pass: bool,
    pub text: String,
}

/// Every claim the reproduction checks.
pub struct Checks {
    pub items: Vec<Check>,
}

impl Checks {
    /// `rows[k][s]` = (actual, `None` where the envelope refused the flight; bound; baseline) of
    /// trajectory k and source s1 … s5; `residual[k][s]` the bound with the module's own residual
    /// (`None` where that flight was refused). A refused flight counts against every claim it
    /// would have supported.
    pub fn new(
        rows: &[Vec<(Option<f64>, f64, f64)>],
        residual: &[Vec<Option<shareguard::Certificate>>],
        own: &Map<String, Value>,
        s5_on_t: Option<f64>,
        t_on_s5: Option<f64>,
        target_seconds: f64,
    ) -> Self {
        let pairs = rows.len() * SOURCES.len();
        let refused = rows
            .iter()
            .flatten()
            .filter(|(a, _, _)| a.is_none())
            .count();
        let refused_text = if refused > 0 {
            format!(" ({refused} flights refused by the target's envelope)")
        } else {
            String::new()
        };
        let holds = rows
            .iter()
            .flatten()
            .filter(|(a, b, _)| a.is_some_and(|a| a <= *b))
            .count();
        let holds_residual = rows
            .iter()
            .zip(residual)
            .flat_map(|(r, c)| r.iter().zip(c))
            .filter(|((a, _, _), c)| a.zip(**c).is_some_and(|(a, c)| a <= c.bound))
            .count();
        let guaranteed_residual = |s: usize| {
            residual
                .iter()
                .filter(|c| {
                    c[s].is_some_and(|c| c.verdict == shareguard::Verdict::GuaranteedPositive)
                })
                .count()
        };
        let guaranteed = |s: usize| rows.iter().filter(|r| r[s].1 < r[s].2).count();
        let similar = [guaranteed(0), guaranteed(1)];
        let dissimilar: usize = (2..5).map(guaranteed).sum();
        // A refused s1/s2 flight improves nothing (ratio 1).
        let improvement = 1.0
            - rows
                .iter()
                .flat_map(|r| [&r[0], &r[1]])
                .map(|(a, _, b)| a.map_or(1.0, |a| a / b))
                .sum::<f64>()
                / (2 * rows.len()) as f64;
        let negative = rows
            .iter()
            .flat_map(|r| r[2..5].iter())
            .filter(|(a, _, b)| a.is_some_and(|a| a > *b))
            .count();
        let own_changes: Vec<(String, Option<f64>)> = ROBOTS
            .iter()
            .map(|r| {
                (
                    r.to_string(),
                    own.get(*r).and_then(|v| v["mean_change"].as_f64()),
                )
            })
            .collect();
        let own_refused: usize = ROBOTS
            .iter()
            .filter_map(|r| own.get(*r).and_then(|v| v["refused"].as_array()))
            .map(Vec::len)
            .sum();
        let own_ok = own_refused == 0
            && own_changes
                .iter()
                .all(|(_, c)| c.is_some_and(|c| c <= -0.40));
        let mut own_text: Vec<String> = own_changes
            .iter()
            .map(|(r, c)| format!("{r} {}", percent(*c, 0)))
            .collect();
        if own_refused > 0 {
            own_text.push(format!(
                "{own_refused} flights refused by the robots' envelopes"
            ));
        }
        let items = vec![
            Check {
                key: "own_robot_improvement",
                pass: own_ok,
                text: format!(
                    "each module reduces its own robot's error by ≥ 40 % on average over the five trajectories: {}",
                    own_text.join(", ")
                ),
            },
            Check {
                key: "bound_holds",
                pass: holds == pairs,
                text: format!(
                    "the bound holds on {holds} of {pairs} trajectory–source pairs{refused_text}"
                ),
            },
            Check {
                key: "bound_with_residual_holds",
                pass: holds_residual == pairs,
                text: format!(
                    "the bound with the module's own residual, Ê*‖y_d‖₂ + (1 + Ê*)‖e_s,s‖₂ per axis, holds on {holds_residual} of {pairs} pairs; with it positive transfer is guaranteed for R_s1 on {}, R_s2 on {} and R_s3–R_s5 on {} of {} pairs",
                    guaranteed_residual(0),
                    guaranteed_residual(1),
                    (2..5).map(guaranteed_residual).sum::<usize>(),
                    3 * rows.len()
                ),
            },
            Check {
                key: "similar_guaranteed",
                pass: similar == [rows.len(), rows.len()],
                text: format!(
                    "positive transfer guaranteed for R_s1 on {} and R_s2 on {} of {} trajectories",
                    similar[0],
                    similar[1],
                    rows.len()
                ),
            },
            Check {
                key: "dissimilar_not_guaranteed",
                pass: dissimilar == 0,
                text: format!("positive transfer guaranteed for R_s3–R_s5 on {dissimilar} of {} pairs", 3 * rows.len()),
            },
            Check {
                key: "similar_improvement",
                pass: improvement >= 0.5,
                text: format!(
                    "R_s1/R_s2 modules improve the target by {:.0} % on average (≥ 50 %; paper {:.0} %)",
                    100.0 * improvement,
                    100.0 * paper::SIMILAR_IMPROVEMENT
                ),
            },
            Check {
                key: "dissimilar_negative",
                pass: 2 * negative > 3 * rows.len(),
                text: format!(
                    "R_s3–R_s5 modules give negative transfer on {negative} of {} pairs (most){refused_text}",
                    3 * rows.len()
                ),
            },
            Check {
                key: "asymmetry_sign",
                pass: s5_on_t.is_some_and(|c| c > 0.0) && t_on_s5.is_some_and(|c| c < 0.0),
                text: format!(
                    "asymmetry: R_s5's module on R_t {} (paper +13 %), R_t's module on R_s5 {} (paper −9 %)",
                    percent(s5_on_t, 1),
                    percent(t_on_s5, 1)
                ),
            },
            Check {
                key: "target_seconds",
                pass: target_seconds < 400.0,
                text: format!(
                    "target data for the estimate {} s < 400 s (paper {} s)",
                    significant(target_seconds, 4),
                    paper::TARGET_SECONDS
                ),
            },
        ];
        Self { items }
    }

    pub fn to_json(&self) -> Value {
        Value::Object(
            self.items
                .iter()
                .map(|c| (c.key.to_string(), json!({"pass": c.pass, "text": c.text})))
                .collect(),
        )
    }
}

/// `+12.3 %` (with `decimals`), or `refused` for a flight the envelope refused.
pub fn percent(change: Option<f64>, decimals: usize) -> String {
    change.map_or("refused".into(), |c| format!("{:+.decimals$} %", 100.0 * c))
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// Three significant digits, or `refused` where a flight has no value.
pub fn s3(v: &Value) -> String {
    if v.is_null() {
        return "refused".into();
    }
    significant(num(v), 3)
}

pub fn table1_csv(r: &Value) -> String {
    let mut out = String::from("source,axis,e_hat,omega_star_rad_s,mean,sigma,paper_e_hat\n");
    for s in SOURCES {
        for a in AXES {
            let e = &r["table1"][s][a];
            let _ = writeln!(
                out,
                "{s},{a},{},{},{},{},{}",
                num(&e["e_hat"]),
                num(&e["omega_star_rad_s"]),
                num(&e["mean"]),
                num(&e["sigma"]),
                num(&e["paper"])
            );
        }
    }
    out
}

pub fn table2_csv(r: &Value) -> String {
    let mut out = String::from(
        "trajectory,source,actual,bound,baseline,guaranteed,bound_holds,source_residual,bound_with_residual,bound_with_residual_holds,refused,paper_actual,paper_bound,paper_baseline\n",
    );
    for row in r["table2"].as_array().into_iter().flatten() {
        for s in SOURCES {
            let c = &row["sources"][s];
            let _ = writeln!(
                out,
                "{},{s},{},{},{},{},{},{},{},{},{},{},{},{}",
                row["trajectory"].as_str().unwrap_or(""),
                num(&c["actual"]),
                num(&c["bound"]),
                num(&c["baseline"]),
                c["guaranteed"],
                c["bound_holds"],
                num(&c["source_residual"]),
                num(&c["bound_with_residual"]),
                c["bound_with_residual_holds"],
                c["refused"].is_string(),
                num(&c["paper"]["actual"]),
                num(&c["paper"]["bound"]),
                num(&row["paper_baseline"])
            );
        }
    }
    out
}

pub fn asymmetry_csv(r: &Value) -> String {
    let mut out = String::from("trajectory,s5_module_on_t_change_y,t_module_on_s5_change_y\n");
    for a in r["asymmetry"]["all_trajectories"]
        .as_array()
        .into_iter()
        .flatten()
    {
        let _ = writeln!(
            out,
            "{},{},{}",
            a["trajectory"].as_str().unwrap_or(""),
            num(&a["source_on_target_change"]),
            num(&a["target_on_source_change"])
        );
    }
    out
}

pub fn own_csv(r: &Value) -> String {
    let mut out = String::from("robot,trajectory,baseline,with_module,change\n");
    for robot in ROBOTS {
        let o = &r["own_robot"][robot];
        for k in 0..5 {
            let _ = writeln!(
                out,
                "{robot},paper-{},{},{},{}",
                k + 1,
                num(&o["baseline"][k]),
                num(&o["with_module"][k]),
                num(&o["change"][k])
            );
        }
    }
    out
}

/// `actual / bound` per source, bold where guaranteed, ⚠ where the bound does not hold; `bound`,
/// `guaranteed` and `holds` are keys of each source's entry, or JSON pointers into it (`/a/b`).
fn certificate_cells(sources: &Value, bound: &str, guaranteed: &str, holds: &str) -> Vec<String> {
    let at = |c: &Value, key: &str| -> Value {
        if key.starts_with('/') {
            c.pointer(key).cloned().unwrap_or(Value::Null)
        } else {
            c[key].clone()
        }
    };
    SOURCES
        .iter()
        .map(|s| {
            let c = &sources[s];
            let cell = format!("{} / {}", s3(&c["actual"]), s3(&at(c, bound)));
            let marked = at(c, guaranteed);
            let cell = if marked.as_bool() == Some(true) || marked == "guaranteed_positive" {
                format!("**{cell}**")
            } else {
                cell
            };
            let warn = if at(c, holds).as_bool() == Some(false) {
                " ⚠"
            } else {
                ""
            };
            format!("{cell}{warn}")
        })
        .collect()
}

/// The claims of the certified bound (`table2[].sources.<s>.certified`) beside the same figures
/// for the paper's bound: it holds on every pair, never guarantees a negative transfer,
/// guarantees R_s1 and R_s2 on every trajectory, and its median tightness actual/bound is ≥ 0.6.
pub fn certified_checks(table2: &Value) -> Vec<Check> {
    let pairs: Vec<(&Value, &Value)> = table2
        .as_array()
        .into_iter()
        .flatten()
        .flat_map(|row| SOURCES.iter().map(move |s| (row, &row["sources"][s])))
        .collect();
    let count = pairs.len();
    let actual = |c: &Value| c["actual"].as_f64();
    let certified = |c: &Value| c["certified"]["bound"].as_f64();
    let guaranteed = |c: &Value| c["certified"]["verdict"] == "guaranteed_positive";
    let holds = pairs
        .iter()
        .filter(|(_, c)| c["certified"]["holds"] == true)
        .count();
    let wrong = pairs
        .iter()
        .filter(|(row, c)| {
            guaranteed(c) && actual(c).is_none_or(|a| a >= row["baseline"].as_f64().unwrap_or(0.0))
        })
        .count();
    let similar = |s: &str| {
        table2
            .as_array()
            .into_iter()
            .flatten()
            .filter(|row| guaranteed(&row["sources"][s]))
            .count()
    };
    let rows = count / SOURCES.len();
    let median = |bound: &dyn Fn(&Value) -> Option<f64>| {
        let mut ratios: Vec<f64> = pairs
            .iter()
            .filter_map(|(_, c)| Some(actual(c)? / bound(c)?))
            .collect();
        ratios.sort_by(f64::total_cmp);
        match ratios.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => ratios[n / 2],
            n => 0.5 * (ratios[n / 2 - 1] + ratios[n / 2]),
        }
    };
    let paper_median = median(&|c: &Value| c["bound"].as_f64());
    let certified_median = median(&certified);
    let paper_holds = pairs
        .iter()
        .filter(|(_, c)| c["bound_holds"] == true)
        .count();
    vec![
        Check {
            key: "certified_bound_holds",
            pass: holds == count,
            text: format!(
                "the certified bound (the learned module's, predicted from the source's side) holds on {holds} of {count} pairs (the paper's bound on {paper_holds})"
            ),
        },
        Check {
            key: "certified_never_guarantees_negative",
            pass: wrong == 0,
            text: format!("the certified bound guarantees a transfer that is not positive on {wrong} of {count} pairs"),
        },
        Check {
            key: "certified_guarantees_similar",
            pass: similar("s1") == rows && similar("s2") == rows,
            text: format!(
                "the certified bound guarantees R_s1 on {} and R_s2 on {} of {rows} trajectories",
                similar("s1"),
                similar("s2")
            ),
        },
        Check {
            key: "certified_tightness",
            pass: certified_median >= 0.6,
            text: format!(
                "median actual / certified bound over the pairs {:.3} (≥ 0.6; the paper's bound {:.3}, its Table II 0.3–0.7)",
                certified_median, paper_median
            ),
        },
    ]
}

/// The whole report.
pub fn report(r: &Value, checks: &Checks, timings: &[(String, f64)], args: &Options) -> String {
    let mut m = String::new();
    let _ = writeln!(
        m,
        "# shareguard reproduce: the paper's Sec. V in simulation\n"
    );
    let _ = writeln!(
        m,
        "Command: `shareguard reproduce --out {}{} --seed {}`. Target R_t = Crazyflie 2.0, sources R_s1 … R_s5 of the simulated fleet (`shareguard-quadrotor`). Every number below was computed by this run; the paper's (Sorocky, Zhou, Schoellig) stand beside ours.\n",
        args.out.display(),
        if args.quick { " --quick" } else { "" },
        args.seed
    );
    let _ = writeln!(m, "## Checks\n");
    for c in &checks.items {
        let _ = writeln!(m, "- [{}] {}", if c.pass { "x" } else { " " }, c.text);
    }
    let _ = writeln!(m, "\n## The modules\n");
    let _ = writeln!(
        m,
        "One feed-forward MLP per robot and axis (window of y_d: 1 s past, 0.5 s preview at 20 Hz; output y_r − y_d), trained with Adam on {} s of baseline flight under a random multisine (0.05–3 rad/s), validation split and early stopping. Validation RMS error of y_r − y_d (mm):\n",
        r["training_seconds_per_module"]
    );
    let _ = writeln!(m, "| robot | x | y | z |\n|---|---|---|---|");
    for module in r["modules"].as_array().into_iter().flatten() {
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} |",
            module["robot"].as_str().unwrap_or(""),
            significant(1e3 * num(&module["axes"]["x"]["validation_rmse_m"]), 3),
            significant(1e3 * num(&module["axes"]["y"]["validation_rmse_m"]), 3),
            significant(1e3 * num(&module["axes"]["z"]["validation_rmse_m"]), 3)
        );
    }
    let _ = writeln!(
        m,
        "\nEach module on its own robot, ‖e‖₂ (m·s^½) without → with, five test trajectories of {TRAJECTORY_S} s (prior work: −{:.0} % on hand-drawn trajectories):\n",
        100.0 * paper::SELF_IMPROVEMENT
    );
    let _ = writeln!(m, "| robot | paper-1 | paper-2 | paper-3 | paper-4 | paper-5 | mean change |\n|---|---|---|---|---|---|---|");
    for robot in ROBOTS {
        let o = &r["own_robot"][robot];
        let cells: Vec<String> = (0..5)
            .map(|k| format!("{} → {}", s3(&o["baseline"][k]), s3(&o["with_module"][k])))
            .collect();
        let _ = writeln!(
            m,
            "| {robot} | {} | {} |",
            cells.join(" | "),
            percent(o["mean_change"].as_f64(), 0)
        );
    }
    let _ = writeln!(m, "\n## Algorithm 1 and Table I\n");
    let _ = writeln!(
        m,
        "Per axis, band W = [{}, {}] rad/s, sinusoids of 0.25 m on the baselines of R_t and R_s1 … R_s5. Iterations x / y / z: {} / {} / {} (paper {} / {} / {}); target data {} s (paper {} s; a module of its own needs {} s).\n",
        BAND.0,
        BAND.1,
        r["iterations"]["x"],
        r["iterations"]["y"],
        r["iterations"]["z"],
        paper::ITERATIONS[0],
        paper::ITERATIONS[1],
        paper::ITERATIONS[2],
        significant(num(&r["target_seconds"]), 4),
        paper::TARGET_SECONDS,
        r["training_seconds_per_module"]
    );
    let _ = writeln!(
        m,
        "| direction | {} |\n|---|---|---|---|---|---|",
        SOURCES.map(|s| format!("Ê*_t,{s} (paper)")).join(" | ")
    );
    for (i, a) in AXES.iter().enumerate() {
        let cells: Vec<String> = SOURCES
            .iter()
            .enumerate()
            .map(|(j, s)| {
                format!(
                    "{} ({})",
                    s3(&r["table1"][s][a]["e_hat"]),
                    paper::TABLE1[i][j]
                )
            })
            .collect();
        let _ = writeln!(m, "| {a} | {} |", cells.join(" | "));
    }
    let multisine = &r["designs"]["multisine"];
    let _ = writeln!(
        m,
        "\nThe multi-frequency design (`design = \"multisine\"`, work in progress): the three axes in one flight, several frequencies each, {} flights, {} s of target flight (plus the same {} s hold experiment; the paper's design above: {} s of flight). The certified bounds of Table II rest on this estimate: its samples spread over W, where the paper's crowd ω*. Both designs' Ê* against the supremum over W (every 0.2 rad/s) of |E| from long experiments (40 s settle, 40 s fitted):\n",
        multisine["flights"],
        significant(num(&multisine["flight_seconds"]), 4),
        significant(num(&multisine["hold_seconds"]), 3),
        significant(num(&r["designs"]["paper"]["flight_seconds"]), 4),
    );
    let long = &r["table1_long_experiment"];
    let _ = writeln!(
        m,
        "| source | axis | Ê* paper design | Ê* multi-frequency | sup_W \\|E\\| long experiments | paper / long | multi-frequency / long |\n|---|---|---|---|---|---|---|"
    );
    for s in SOURCES {
        for a in AXES {
            let (paper, multisine) = (
                num(&r["table1"][s][a]["e_hat"]),
                num(&r["table1_multisine"][s][a]["e_hat"]),
            );
            let truth = long[s][a].as_f64();
            let ratio = |e: f64| truth.map_or("–".to_string(), |t| format!("{:.3}", e / t));
            let _ = writeln!(
                m,
                "| {s} | {a} | {} | {} | {} | {} | {} |",
                s3(&r["table1"][s][a]["e_hat"]),
                s3(&r["table1_multisine"][s][a]["e_hat"]),
                truth.map_or("– (not run with --quick)".to_string(), |t| significant(
                    t, 3
                )),
                ratio(paper),
                ratio(multisine)
            );
        }
    }
    let _ = writeln!(m, "\n## Table II\n");
    let _ = writeln!(
        m,
        "Actual 3-D error e_t,sn with R_sn's module on R_t / bound e*_t,sn = (Σ (Ê*_axis ‖y_d,axis‖₂)²)^½; **bold** = positive transfer guaranteed (e* < e_t,b); the paper's values in parentheses. m·s^½.\n"
    );
    let _ = writeln!(
        m,
        "| traj. | {} | e_t,b |\n|---|---|---|---|---|---|---|",
        SOURCES.map(|s| format!("R_{s}: e / e*")).join(" | ")
    );
    for (k, row) in r["table2"].as_array().into_iter().flatten().enumerate() {
        let cells: Vec<String> =
            certificate_cells(&row["sources"], "bound", "guaranteed", "bound_holds")
                .into_iter()
                .zip(paper::TABLE2[k].0)
                .map(|(cell, (pa, pb))| format!("{cell} ({pa} / {pb})"))
                .collect();
        let _ = writeln!(
            m,
            "| {} | {} | {} ({}) |",
            row["trajectory"].as_str().unwrap_or(""),
            cells.join(" | "),
            s3(&row["baseline"]),
            paper::TABLE2[k].1
        );
    }
    let _ = writeln!(m, "\n⚠ = the actual error exceeds the bound.\n");
    let _ = writeln!(
        m,
        "The certified bound, the default verdict (`certified` in reproduce.json): the tightest bound valid for the learned module shared, from the source's side only (nothing flown on the target but Algorithm 1 and the hold experiment). Per axis ‖E ẑ‖₂ + ‖ẑ − y_d‖₂ + (1 + S)δ, with ẑ the source's output under its module predicted by its loop identified on its own baseline data, δ that model's error allowance, and ‖E ẑ‖₂ from ẑ's spectrum against U = μ + 3σ (kind `module`, `shareguard::bound::module_bound`), or Ê*‖y_d‖₂ + (1 + Ê*)(‖ẑ − y_d‖₂ + δ) when smaller (kind `residual`). Actual / certified; **bold** = guaranteed; n/c = not certified (its reasons in reproduce.json).\n"
    );
    let _ = writeln!(
        m,
        "| traj. | {} | e_t,b |\n|---|---|---|---|---|---|---|",
        SOURCES.map(|s| format!("R_{s}")).join(" | ")
    );
    for row in r["table2"].as_array().into_iter().flatten() {
        let cells: Vec<String> = certificate_cells(
            &row["sources"],
            "/certified/bound",
            "/certified/verdict",
            "/certified/holds",
        )
        .into_iter()
        .zip(SOURCES)
        .map(
            |(cell, s)| match row["sources"][s]["certified"]["verdict"].as_str() {
                Some("not_certified") => format!("{cell} n/c"),
                _ => cell,
            },
        )
        .collect();
        let _ = writeln!(
            m,
            "| {} | {} | {} |",
            row["trajectory"].as_str().unwrap_or(""),
            cells.join(" | "),
            s3(&row["baseline"])
        );
    }
    let _ = writeln!(m);
    let _ = writeln!(
        m,
        "Flights start in hover: {} s at rest, then a {} s smooth ramp onto the paper's sinusoids (\"How the test flights start\" below). As written from t = 0, the same flights give (actual / bound; **bold** = guaranteed):\n",
        s3(&r["onset"]["hold_s"]),
        s3(&r["onset"]["ramp_s"])
    );
    let _ = writeln!(
        m,
        "| traj. | {} | e_t,b |\n|---|---|---|---|---|---|---|",
        SOURCES.map(|s| format!("R_{s}")).join(" | ")
    );
    for row in r["table2_as_written"].as_array().into_iter().flatten() {
        let _ = writeln!(
            m,
            "| {} | {} | {} |",
            row["trajectory"].as_str().unwrap_or(""),
            certificate_cells(&row["sources"], "bound", "guaranteed", "bound_holds").join(" | "),
            s3(&row["baseline"])
        );
    }
    let _ = writeln!(m);
    let _ = writeln!(
        m,
        "The same flights against the bound that also counts the module's own residual e_s,s (R_sn's module flown on R_sn, same y_d): per axis Ê*‖y_d‖₂ + (1 + Ê*)‖e_s,s‖₂ (derivation in `shareguard::bound::residual_bound`, `crates/core/src/bound.rs`). Actual / bound with residual; **bold** = guaranteed with it.\n"
    );
    let _ = writeln!(
        m,
        "| traj. | {} | e_t,b |\n|---|---|---|---|---|---|---|",
        SOURCES.map(|s| format!("R_{s}")).join(" | ")
    );
    for row in r["table2"].as_array().into_iter().flatten() {
        let _ = writeln!(
            m,
            "| {} | {} | {} |",
            row["trajectory"].as_str().unwrap_or(""),
            certificate_cells(
                &row["sources"],
                "bound_with_residual",
                "guaranteed_with_residual",
                "bound_with_residual_holds"
            )
            .join(" | "),
            s3(&row["baseline"])
        );
    }
    let _ = writeln!(m);
    let _ = writeln!(m, "## Asymmetry (y axis) and Fig. 3\n");
    let _ = writeln!(
        m,
        "Relative change of ‖e_y‖₂ (positive = worse). Paper (one trajectory): R_s5's module on R_t +13 %, R_t's module on R_s5 −9 %.\n"
    );
    let _ = writeln!(
        m,
        "| trajectory | R_s5's module on R_t | R_t's module on R_s5 |\n|---|---|---|"
    );
    for a in r["asymmetry"]["all_trajectories"]
        .as_array()
        .into_iter()
        .flatten()
    {
        let _ = writeln!(
            m,
            "| {} | {} | {} |",
            a["trajectory"].as_str().unwrap_or(""),
            percent(a["source_on_target_change"].as_f64(), 1),
            percent(a["target_on_source_change"].as_f64(), 1)
        );
    }
    let _ = writeln!(
        m,
        "\n![Fig. 3: y_d, the reference from R_s5's module, y_a with and without it](fig3_asymmetry.svg)\n"
    );
    let _ = writeln!(m, "## Example 1\n");
    for key in ["t_0.5_s_0.2", "t_0.2_s_0.5"] {
        let e = &r["example1"][key];
        let _ = writeln!(
            m,
            "- τ_t = {} s, τ_s = {} s: ‖e_t,s‖₂/‖e_t,b‖₂ closed form {} , simulated {}; positive transfer (τ_s < 2τ_t): {}",
            e["tau_target_s"], e["tau_source_s"], s3(&e["closed_form_ratio"]), significant(num(&e["simulated_ratio"]), 6), e["closed_form_positive"]
        );
    }
    let _ = writeln!(m, "\n## Where and why we differ from the paper\n");
    m.push_str(DIFFERENCES);
    let _ = writeln!(m, "\n## Wall time\n");
    let _ = writeln!(m, "| stage | s |\n|---|---|");
    for (n, s) in timings {
        let _ = writeln!(m, "| {n} | {} |", significant(*s, 3));
    }
    let _ = writeln!(
        m,
        "\nFiles: `table1.csv/json`, `table2.csv/json`, `asymmetry.csv/json`, `own_robot.csv/json`, `reproduce.json` (everything), `timings.json`, `fig3_asymmetry.svg`, `modules/*.safetensors`."
    );
    m
}

/// The physics behind the differences (measured on the default run; see README).
const DIFFERENCES: &str = include_str!("differences.md");

#[cfg(test)]
mod tests {
    use super::*;
    use shareguard::Certificate;

    #[test]
    fn a_refused_flight_counts_against_the_claims_and_reads_refused() {
        // Five trajectories; on the first, s2's module was refused by the target's envelope.
        let row = |refused: bool| {
            vec![
                (Some(0.05), 0.06, 0.6),
                (if refused { None } else { Some(0.05) }, 0.06, 0.6),
                (Some(0.9), 2.2, 0.6),
                (Some(0.9), 2.2, 0.6),
                (Some(0.9), 2.2, 0.6),
            ]
        };
        let rows: Vec<_> = (0..5).map(|k| row(k == 0)).collect();
        let residual: Vec<Vec<Option<Certificate>>> = rows
            .iter()
            .map(|r| {
                r.iter()
                    .map(|(a, b, e)| a.map(|_| Certificate::new(2.0 * b, *e)))
                    .collect()
            })
            .collect();
        let own: Map<String, Value> = ROBOTS
            .iter()
            .map(|r| (r.to_string(), json!({"mean_change": -0.9, "refused": []})))
            .collect();
        let checks = Checks::new(&rows, &residual, &own, Some(0.5), None, 100.0);
        let check = |key: &str| checks.items.iter().find(|c| c.key == key).unwrap();
        assert!(!check("bound_holds").pass);
        assert!(check("bound_holds").text.contains("24 of 25"));
        assert!(check("bound_holds").text.contains("1 flights refused"));
        assert!(check("bound_with_residual_holds")
            .text
            .contains("holds on 24 of 25"));
        // The refused s2 flight improves nothing: (9 × 0.05/0.6 + 1) / 10.
        let expected = 1.0 - (9.0 * 0.05 / 0.6 + 1.0) / 10.0;
        assert!(check("similar_improvement")
            .text
            .contains(&format!("{:.0} %", 100.0 * expected)));
        assert!(!check("asymmetry_sign").pass);
        assert!(check("asymmetry_sign")
            .text
            .contains("R_t's module on R_s5 refused"));
        assert!(check("own_robot_improvement").pass);

        let sources = json!({
            "s1": {"actual": 0.05, "bound": 0.06, "guaranteed": true, "bound_holds": true},
            "s2": {"actual": null, "bound": 0.06, "guaranteed": true, "bound_holds": null},
            "s3": {"actual": 0.9, "bound": 0.8, "guaranteed": false, "bound_holds": false},
            "s4": {"actual": 0.9, "bound": 2.2, "guaranteed": false, "bound_holds": true},
            "s5": {"actual": 0.9, "bound": 2.2, "guaranteed": false, "bound_holds": true},
        });
        let cells = certificate_cells(&sources, "bound", "guaranteed", "bound_holds");
        assert_eq!(cells[0], "**0.05 / 0.06**");
        assert_eq!(cells[1], "**refused / 0.06**");
        assert_eq!(cells[2], "0.9 / 0.8 ⚠");
    }
}
