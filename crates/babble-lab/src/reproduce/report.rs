//! `report.md` and a self-contained `report.html`: one row per thesis claim (the claim, the
//! thesis's number, ours, a verdict computed from the numbers by the rule the row states), then
//! each experiment's figures and wall time.

use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

#[cfg(test)]
use super::Reduced;
use super::verdict::{Evidence, verdict};
use super::{ExperimentOutcome, Record, Settings};
use crate::error::{Error, Result};
use crate::output::write_atomic;

/// How far our number agrees with the thesis's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The claim holds in our numbers by the stated rule.
    Reproduced,
    /// The direction holds but not the size (or only some conditions hold).
    Partly,
    /// The claim does not hold in our numbers.
    NotReproduced,
    /// The run is too small to decide (e.g. one seed per condition).
    Inconclusive,
}

impl Verdict {
    /// How the report prints it (`not reproduced`).
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Partly => "partly",
            Verdict::NotReproduced => "not reproduced",
            Verdict::Inconclusive => "inconclusive",
        }
    }
}

/// One row of the claims table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Claim {
    /// The thesis's claim in a few words.
    pub claim: String,
    /// The thesis's number (with its section or figure).
    pub thesis: String,
    /// Our number: mean and spread over seeds, and a test statistic where the thesis gives one.
    pub ours: String,
    /// The verdict.
    pub verdict: Verdict,
    /// The rule that turned the numbers into the verdict.
    pub rule: String,
    /// The test behind the verdict and its p (`log-rank p = 0.031; n = 5 per group`); empty
    /// in result files written before rows printed it.
    #[serde(default)]
    pub test: String,
    /// The prefix of the cells the row reads when it reads only some of its experiment's
    /// (`crank/` for Figure 2.6's crank rows): a run on record decides it once those cells have
    /// finished ([`super::RecordedExperiment::counted`]). `None`: every cell.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cells: Option<String>,
}

impl Claim {
    /// A row scored by the one rule ([`verdict`]): `condition` is what "reproduced" asks of the
    /// effect (`>= 40 % fewer iterations`), the rule text and the test column follow from
    /// `evidence`.
    pub fn scored(claim: String, thesis: String, ours: String, evidence: &Evidence, condition: &str) -> Self {
        Self {
            claim,
            thesis,
            ours,
            verdict: verdict(evidence),
            rule: evidence.rule(condition),
            test: evidence.summary(),
            cells: None,
        }
    }
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// Standard base64 (RFC 4648, with padding), for images inlined in HTML.
pub fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// One markdown row of the claims or goals table, with the full-size column when given.
fn md_row(md: &mut String, id: &str, c: &Claim, full: Option<&str>) {
    let full = full.map_or(String::new(), |f| format!(" {} |", md_cell(f)));
    let _ = writeln!(
        md,
        "| {id} | {} | {} | {} | {} | **{}** |{full} {} |",
        md_cell(&c.claim),
        md_cell(&c.thesis),
        md_cell(&c.ours),
        md_cell(&c.test),
        c.verdict.label(),
        md_cell(&c.rule)
    );
}

/// `Thesis claims: 12 — 3 reproduced, 2 partly, 5 not reproduced, 2 inconclusive.`
pub fn tally_line(outcomes: &[ExperimentOutcome]) -> String {
    let verdicts: Vec<Verdict> =
        outcomes.iter().flat_map(|o| o.reduced.claims.iter().map(|c| c.verdict)).collect();
    let count = |v: Verdict| verdicts.iter().filter(|&&x| x == v).count();
    format!(
        "Thesis claims: {} — {} reproduced, {} partly, {} not reproduced, {} inconclusive.",
        verdicts.len(),
        count(Verdict::Reproduced),
        count(Verdict::Partly),
        count(Verdict::NotReproduced),
        count(Verdict::Inconclusive)
    )
}

fn markdown(settings: &Settings, outcomes: &[ExperimentOutcome], record: Option<&Record>) -> String {
    let mut md = String::from("# babble: reproduction report\n\n");
    let size =
        if settings.quick { "quick (CI-sized: fewer seeds, shorter runs)" } else { "full (thesis-sized)" };
    let _ = writeln!(
        md,
        "Size: {size}. Seeds: {}.{}\n",
        settings.seeds.map_or("each experiment's thesis count".into(), |n| n.to_string()),
        settings
            .cells
            .as_ref()
            .map_or(String::new(), |p| format!(" Only the cells whose id starts with `{p}`."))
    );
    md.push_str("Verdicts are computed from the numbers by one rule (reproduced: the thesis's direction, its size and its significance level; partly: its direction with p < 0.10 or a CI excluding 0; inconclusive: fewer than 2 runs per group); each row names its test. A quick run uses fewer seeds and shorter training, so its verdicts speak for the quick size only.\n\n");
    if let Some(r) = record {
        let _ = writeln!(md, "{}\n", r.tally_line());
        let _ = writeln!(md, "This run: {}\n", tally_line(outcomes));
        md.push_str("The column \"full size (on record)\" is each claim's verdict in the full-size runs committed under the record folder, reduced with the current rules over the cells finished so far (n of m cells, with the commits that ran them).\n\n");
        md.push_str(
            "| experiment | claim | thesis | ours | test | verdict | full size (on record) | rule |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n",
        );
    } else {
        let _ = writeln!(md, "{}\n", tally_line(outcomes));
        md.push_str(
            "| experiment | claim | thesis | ours | test | verdict | rule |\n| --- | --- | --- | --- | --- | --- | --- |\n",
        );
    }
    for o in outcomes {
        for c in &o.reduced.claims {
            md_row(&mut md, &o.id, c, record.map(|r| r.verdict_of(&o.id, &c.claim)).as_deref());
        }
    }
    if outcomes.iter().any(|o| !o.reduced.goals.is_empty()) {
        md.push_str("\n## babble's goals\n\nbabble's own targets (not thesis claims), scored by the rule in each row.\n\n");
        md.push_str("| experiment | goal | target | ours | test | verdict | rule |\n| --- | --- | --- | --- | --- | --- | --- |\n");
        for o in outcomes {
            for c in &o.reduced.goals {
                md_row(&mut md, &o.id, c, None);
            }
        }
    }
    md.push_str("\n## Experiments\n\n| experiment | what | wall time [s] |\n| --- | --- | --- |\n");
    for o in outcomes {
        let _ = writeln!(md, "| {} | {} | {:.1} |", o.id, md_cell(&o.title), o.seconds);
    }
    for o in outcomes {
        let _ = writeln!(md, "\n### {}: {}\n", o.id, o.title);
        for f in &o.reduced.figures {
            let _ = writeln!(md, "![{}]({})\n", f.display(), f.display());
        }
    }
    md
}

/// One HTML row of the claims or goals table, with the full-size column when given.
fn html_row(h: &mut String, id: &str, c: &Claim, full: Option<&str>) {
    let full = full.map_or(String::new(), |f| format!("<td>{}</td>", html_escape(f)));
    let _ = write!(
        h,
        "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td><b>{}</b></td>{full}<td>{}</td></tr>",
        html_escape(id),
        html_escape(&c.claim),
        html_escape(&c.thesis),
        html_escape(&c.ours),
        html_escape(&c.test),
        c.verdict.label(),
        html_escape(&c.rule)
    );
}

fn html(
    out: &Path,
    settings: &Settings,
    outcomes: &[ExperimentOutcome],
    record: Option<&Record>,
) -> Result<String> {
    let mut h = String::from(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>babble report</title><style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 8px;vertical-align:top}img{max-width:100%}</style></head><body><h1>babble: reproduction report</h1>",
    );
    let _ = write!(h, "<p>Size: {}.</p>", if settings.quick { "quick" } else { "full" });
    if let Some(r) = record {
        let _ = write!(h, "<p>{}</p>", html_escape(&r.tally_line()));
    }
    let _ = write!(h, "<p>{}</p>", html_escape(&tally_line(outcomes)));
    let full_th = if record.is_some() { "<th>full size (on record)</th>" } else { "" };
    let _ = write!(
        h,
        "<table><tr><th>experiment</th><th>claim</th><th>thesis</th><th>ours</th><th>test</th><th>verdict</th>{full_th}<th>rule</th></tr>"
    );
    for o in outcomes {
        for c in &o.reduced.claims {
            html_row(&mut h, &o.id, c, record.map(|r| r.verdict_of(&o.id, &c.claim)).as_deref());
        }
    }
    h.push_str("</table>");
    if outcomes.iter().any(|o| !o.reduced.goals.is_empty()) {
        h.push_str("<h2>babble's goals</h2><table><tr><th>experiment</th><th>goal</th><th>target</th><th>ours</th><th>test</th><th>verdict</th><th>rule</th></tr>");
        for o in outcomes {
            for c in &o.reduced.goals {
                html_row(&mut h, &o.id, c, None);
            }
        }
        h.push_str("</table>");
    }
    for o in outcomes {
        let _ = write!(
            h,
            "<h2>{}: {}</h2><p>wall time {:.1} s</p>",
            html_escape(&o.id),
            html_escape(&o.title),
            o.seconds
        );
        for f in &o.reduced.figures {
            let path = out.join(f);
            let bytes = std::fs::read(&path).map_err(|e| Error::io(&path, e))?;
            let _ = write!(
                h,
                "<p><img alt=\"{}\" src=\"data:image/png;base64,{}\"></p>",
                html_escape(&f.display().to_string()),
                base64(&bytes)
            );
        }
    }
    h.push_str("</body></html>\n");
    Ok(h)
}

/// Writes `out/report.md` and `out/report.html`.
pub fn write_report(out: &Path, settings: &Settings, outcomes: &[ExperimentOutcome]) -> Result<()> {
    write_report_with_record(out, settings, outcomes, None)
}

/// [`write_report`] with the full-size verdicts on record beside each row and their tally at
/// the top ([`Record`]).
pub fn write_report_with_record(
    out: &Path,
    settings: &Settings,
    outcomes: &[ExperimentOutcome],
    record: Option<&Record>,
) -> Result<()> {
    write_atomic(&out.join("report.md"), markdown(settings, outcomes, record).as_bytes())?;
    write_atomic(&out.join("report.html"), html(out, settings, outcomes, record)?.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        for (input, want) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), want);
        }
    }

    fn row(claim: &str, verdict: Verdict) -> Claim {
        let (claim, thesis, ours, rule, test) =
            (claim.into(), "t".into(), "o".into(), "r".into(), "log-rank p = 0.5".into());
        Claim { claim, thesis, ours, verdict, rule, test, cells: None }
    }

    #[test]
    fn goals_stay_out_of_the_claims_table_and_the_tally() {
        let reduced = Reduced {
            claims: vec![
                row("fewer iterations", Verdict::Partly),
                row("higher success", Verdict::Inconclusive),
            ],
            goals: vec![row("wall time 10x below the thesis", Verdict::Reproduced)],
            figures: vec![],
        };
        let outcome = ExperimentOutcome { id: "fig2.12".into(), title: "x".into(), seconds: 1.0, reduced };
        let md = markdown(&Settings::new(true, None, vec![]), std::slice::from_ref(&outcome), None);
        assert!(
            md.contains("Thesis claims: 2 — 0 reproduced, 1 partly, 0 not reproduced, 1 inconclusive."),
            "{md}"
        );
        let (claims, goals) = md.split_once("## babble's goals").unwrap();
        assert!(claims.contains("fewer iterations") && !claims.contains("wall time"), "{claims}");
        assert!(goals.contains("wall time 10x below the thesis"), "{goals}");
        assert!(claims.contains("| log-rank p = 0.5 | **partly** |"), "{claims}");
    }

    #[test]
    fn a_quick_report_shows_the_full_size_verdict_on_record_beside_each_row() {
        let reduced = Reduced {
            claims: vec![
                row("fewer iterations", Verdict::Inconclusive),
                row("higher success", Verdict::Partly),
            ],
            ..Reduced::default()
        };
        let outcome = ExperimentOutcome { id: "fig2.6".into(), title: "x".into(), seconds: 1.0, reduced };
        let recorded = super::super::RecordedExperiment {
            run: "ch2".into(),
            id: "fig2.6".into(),
            cells_done: 5,
            cells_total: 80,
            cells_left: (5..80).map(|k| format!("cell{k}")).collect(),
            commits: vec!["329331a".into()],
            claims: vec![row("fewer iterations", Verdict::NotReproduced)],
            error: None,
        };
        let record = Record {
            dir: "docs/runs".into(),
            experiments: vec![recorded],
            known: vec!["fig2.6".into(), "fig2.9".into()],
        };
        let md = markdown(&Settings::new(true, None, vec![]), std::slice::from_ref(&outcome), Some(&record));
        let first = md.lines().find(|l| l.starts_with("At full size")).unwrap();
        assert!(
            first.contains(
                "1 thesis claims scored — 0 reproduced, 0 partly, 0 not reproduced, 1 inconclusive"
            ) && first.contains("1 of 2 experiments (fig2.9)"),
            "{first}"
        );
        // 5 of 80 cells: the run on record cannot decide yet, whatever its interim verdict.
        let column = "inconclusive (unfinished; so far not reproduced) (ch2: 5 of 80 cells, 329331a)";
        assert!(md.contains(&format!("| **inconclusive** | {column} |")), "{md}");
        assert!(md.contains("| **partly** | not scored yet (ch2: 5 of 80 cells, 329331a) |"), "{md}");
        let other = ExperimentOutcome { id: "fig2.9".into(), ..outcome };
        let md = markdown(&Settings::new(true, None, vec![]), &[other], Some(&record));
        assert!(md.contains("| no full-size run on record |"), "{md}");
    }
}
