//! Studies as one trait: a study (the robustness block's sweeps, grid and Monte Carlo over the
//! designs and baselines; the frontier's widths over its commanded points) lists its work
//! units, assembles its output into the model and names its files. The run, a shard, `psc
//! merge` and the reports loop over [`studies`]; the output files of a problem are one registry
//! ([`OutputFile`], [`planned_files`]) that `report::write_all` writes and the batch's
//! collision check reads.
//!
//! Work units are counted over the studies in order, command after command: the robustness
//! block's commands × its layout (`SweepShape::unit_count`), then the frontier's commanded
//! points × the 1-D sweep units (`SweepShape::sweep_unit_count`): the one layout a shard
//! computes by ([`Selection::takes`]) and merge gathers by.

use crate::command::Command;
use crate::model::SolvedProblem;
use crate::problem::{FrontierSpec, Problem, RobustnessSpec, export_of, label_file_part};
use crate::result::Widths;
use crate::robustness::{SweepPlan, SweepShape, UnitValue};
use crate::shard::{ReadShard, Selection};
use crate::sim::SimError;

/// One kind of output file of a problem, in the order a problem's files are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum OutputFile {
    /// `<name>.json`: the complete result.
    Json,
    /// `<name>.md`: the Markdown summary.
    Markdown,
    /// `<name>.csv`: one row per design and baseline.
    DesignsCsv,
    /// `<name>-command.svg`: the commands and responses.
    CommandSvg,
    /// `<name>-sweeps.csv`: every 1-D sweep point.
    SweepsCsv,
    /// `<name>-robustness.svg`: Vib% against each swept parameter.
    RobustnessSvg,
    /// `<name>-frontier.csv`: every frontier point.
    FrontierCsv,
    /// `<name>-frontier.svg`: width against manoeuvre time.
    FrontierSvg,
    /// `<name>-monte-carlo.csv`: Vib% of every command on every random plant.
    MonteCarloCsv,
    /// `<name>-monte-carlo.svg`: the empirical distributions.
    MonteCarloSvg,
    /// `<name>-grid-<design>.svg`: the depth × cable-length grid of one design.
    GridSvg,
    /// `<name>-<design>-trajectory.csv`: the sampled command of one design (`export`).
    Trajectory,
}

impl OutputFile {
    /// Every kind, in writing order.
    pub const ALL: [OutputFile; 12] = [
        OutputFile::Json,
        OutputFile::Markdown,
        OutputFile::DesignsCsv,
        OutputFile::CommandSvg,
        OutputFile::SweepsCsv,
        OutputFile::RobustnessSvg,
        OutputFile::FrontierCsv,
        OutputFile::FrontierSvg,
        OutputFile::MonteCarloCsv,
        OutputFile::MonteCarloSvg,
        OutputFile::GridSvg,
        OutputFile::Trajectory,
    ];

    /// The table name of a per-problem CSV (the binding's `to_dataframe(table=…)`).
    pub fn table(self) -> Option<&'static str> {
        match self {
            OutputFile::DesignsCsv => Some("designs"),
            OutputFile::SweepsCsv => Some("sweeps"),
            OutputFile::FrontierCsv => Some("frontier"),
            OutputFile::MonteCarloCsv => Some("monte_carlo"),
            _ => None,
        }
    }

    /// Whether there is one file per design (named by its label).
    pub fn per_design(self) -> bool {
        matches!(self, OutputFile::GridSvg | OutputFile::Trajectory)
    }

    /// The file's name for problem `name` (and design `label`, for a per-design file).
    pub fn file_name(self, name: &str, label: &str) -> String {
        let suffix = match self {
            OutputFile::Json => ".json",
            OutputFile::Markdown => ".md",
            OutputFile::DesignsCsv => ".csv",
            OutputFile::CommandSvg => "-command.svg",
            OutputFile::SweepsCsv => "-sweeps.csv",
            OutputFile::RobustnessSvg => "-robustness.svg",
            OutputFile::FrontierCsv => "-frontier.csv",
            OutputFile::FrontierSvg => "-frontier.svg",
            OutputFile::MonteCarloCsv => "-monte-carlo.csv",
            OutputFile::MonteCarloSvg => "-monte-carlo.svg",
            OutputFile::GridSvg => return format!("{name}-grid-{}.svg", label_file_part(label)),
            OutputFile::Trajectory => {
                return format!("{name}-{}-trajectory.csv", label_file_part(label));
            }
        };
        format!("{name}{suffix}")
    }
}

/// One file a problem may write: its kind, the design it belongs to (per-design kinds) and
/// its name.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedFile {
    /// What it holds.
    pub kind: OutputFile,
    /// The design (index into the problem's designs) of a per-design file.
    pub design: Option<usize>,
    /// Its file name.
    pub name: String,
}

/// Every file a problem may write, in writing order (a superset: a file whose study turns
/// out empty is not written): the result, its summary, the designs' table and the command
/// figure, every study's files, and each exported design's trajectory.
pub fn planned_files(p: &Problem) -> Vec<PlannedFile> {
    let mut kinds = vec![
        OutputFile::Json,
        OutputFile::Markdown,
        OutputFile::DesignsCsv,
        OutputFile::CommandSvg,
        OutputFile::Trajectory,
    ];
    for s in studies(p) {
        kinds.extend(s.files());
    }
    kinds.sort();
    kinds.dedup();
    let mut out = Vec::new();
    for kind in kinds {
        if !kind.per_design() {
            out.push(PlannedFile {
                kind,
                design: None,
                name: kind.file_name(&p.name, ""),
            });
            continue;
        }
        for (i, d) in p.designs.iter().enumerate() {
            if kind == OutputFile::Trajectory && export_of(p, d).is_none() {
                continue;
            }
            out.push(PlannedFile {
                kind,
                design: Some(i),
                name: kind.file_name(&p.name, &d.label),
            });
        }
    }
    out
}

/// The names of [`planned_files`]: what the batch's collision check compares.
pub fn output_files(p: &Problem) -> Vec<String> {
    planned_files(p).into_iter().map(|f| f.name).collect()
}

/// A study of a problem: its work units, its output and its files.
pub trait Study {
    /// The output files it writes (per-design kinds once).
    fn files(&self) -> Vec<OutputFile>;
    /// The commands it evaluates, in unit order.
    fn commands(&self, model: &SolvedProblem) -> Vec<Command>;
    /// The work units of each command, from the robustness block's layout.
    fn units_per_command(&self, shape: &SweepShape) -> usize;
    /// Every unit of `cmds` (its [`Self::commands`]): its output, put into the model.
    fn evaluate(
        &self,
        plan: &SweepPlan,
        cmds: &[Command],
        model: &mut SolvedProblem,
    ) -> Result<(), SimError>;
    /// Its output from every command's unit values (a merged shard set), put into the model.
    fn assemble(&self, shape: &SweepShape, values: &[Vec<UnitValue>], model: &mut SolvedProblem);
}

/// The robustness block: the 1-D sweeps, the depth × cable grid and the Monte Carlo samples
/// of every design with a command and every baseline.
struct Robustness<'a> {
    spec: &'a RobustnessSpec,
}

impl Study for Robustness<'_> {
    fn files(&self) -> Vec<OutputFile> {
        let mut f = vec![OutputFile::SweepsCsv, OutputFile::RobustnessSvg];
        if self.spec.monte_carlo.is_some() {
            f.extend([OutputFile::MonteCarloCsv, OutputFile::MonteCarloSvg]);
        }
        if self.spec.grid.is_some() {
            f.push(OutputFile::GridSvg);
        }
        f
    }

    fn commands(&self, model: &SolvedProblem) -> Vec<Command> {
        model.robustness_commands().into_iter().cloned().collect()
    }

    fn units_per_command(&self, shape: &SweepShape) -> usize {
        shape.unit_count()
    }

    fn evaluate(
        &self,
        plan: &SweepPlan,
        cmds: &[Command],
        model: &mut SolvedProblem,
    ) -> Result<(), SimError> {
        let mut reports = Vec::with_capacity(cmds.len());
        for cmd in cmds {
            let values = plan.unit_values(cmd, &|_| true)?;
            crate::interrupt::done(1);
            reports.push(
                plan.shape
                    .assemble(&values.into_iter().flatten().collect::<Vec<_>>()),
            );
        }
        model.attach_robustness(reports);
        Ok(())
    }

    fn assemble(&self, shape: &SweepShape, values: &[Vec<UnitValue>], model: &mut SolvedProblem) {
        model.attach_robustness(values.iter().map(|v| shape.assemble(v)).collect());
    }
}

/// The frontier: the widths of the 1-D sweeps of every commanded point, then the baselines'
/// points and the Pareto sets (after the robustness block).
struct Frontier<'a> {
    _spec: &'a FrontierSpec,
}

impl Study for Frontier<'_> {
    fn files(&self) -> Vec<OutputFile> {
        vec![OutputFile::FrontierCsv, OutputFile::FrontierSvg]
    }

    fn commands(&self, model: &SolvedProblem) -> Vec<Command> {
        model.frontier_commands().to_vec()
    }

    fn units_per_command(&self, shape: &SweepShape) -> usize {
        shape.sweep_unit_count()
    }

    /// Each band grown from nominal ([`SweepPlan::band`]): the same widths the full sweeps of
    /// a shard set give.
    fn evaluate(
        &self,
        plan: &SweepPlan,
        cmds: &[Command],
        model: &mut SolvedProblem,
    ) -> Result<(), SimError> {
        use rayon::prelude::*;
        let widths = cmds
            .par_iter()
            .map(|cmd| {
                let bands = (0..plan.shape.sweeps.len())
                    .map(|i| {
                        let (w, _, open) = plan.band(i, cmd)?;
                        Ok((plan.shape.sweeps[i].0, w, open))
                    })
                    .collect::<Result<Vec<_>, SimError>>()?;
                Ok(Widths::from_bands(&bands))
            })
            .collect::<Result<Vec<_>, SimError>>()?;
        crate::interrupt::done(cmds.len());
        model.attach_frontier(widths);
        Ok(())
    }

    fn assemble(&self, shape: &SweepShape, values: &[Vec<UnitValue>], model: &mut SolvedProblem) {
        let widths = values
            .iter()
            .map(|v| Widths::from_bands(&shape.sweep_widths(v)))
            .collect();
        model.attach_frontier(widths);
    }
}

/// The studies of a problem, in unit order (the robustness block before the frontier, whose
/// Pareto sets read the baselines' robustness).
pub fn studies(p: &Problem) -> Vec<Box<dyn Study + '_>> {
    let mut out: Vec<Box<dyn Study + '_>> = Vec::new();
    if let Some(spec) = &p.robustness {
        out.push(Box::new(Robustness { spec }));
    }
    if let Some(spec) = &p.frontier {
        out.push(Box::new(Frontier { _spec: spec }));
    }
    out
}

/// The selected units of every study of problem `index` (batch index), as (command, unit,
/// value) over the studies' commands in order; with [`Selection::All`], every study's output
/// put into the model instead (and no units returned).
pub(crate) fn compute(
    problem: &Problem,
    plan: &SweepPlan,
    model: &mut SolvedProblem,
    index: usize,
    selection: Selection,
) -> Result<Vec<(usize, usize, UnitValue)>, SimError> {
    let work: Vec<(Box<dyn Study + '_>, Vec<Command>)> = studies(problem)
        .into_iter()
        .map(|s| {
            let cmds = s.commands(model);
            (s, cmds)
        })
        .collect();
    crate::interrupt::plan(work.iter().map(|w| w.1.len()).sum());
    let mut units = Vec::new();
    let (mut ci, mut first) = (0, 0);
    for (study, cmds) in &work {
        if selection == Selection::All {
            study.evaluate(plan, cmds, model)?;
            continue;
        }
        let count = study.units_per_command(&plan.shape);
        for cmd in cmds {
            let takes = |u: usize| u < count && selection.takes(index, first + u);
            let values = plan.unit_values(cmd, &takes)?;
            crate::interrupt::done(1);
            units.extend(
                values
                    .into_iter()
                    .enumerate()
                    .filter_map(|(u, v)| v.map(|v| (ci, u, v))),
            );
            ci += 1;
            first += count;
        }
    }
    Ok(units)
}

/// Merges problem `index` of a checked shard set: every study's output from its units.
pub(crate) fn merge(
    problem: &Problem,
    spec: &RobustnessSpec,
    model: &mut SolvedProblem,
    shards: &[ReadShard],
    index: usize,
) -> Result<(), String> {
    let shape = SweepShape::new(spec);
    let work: Vec<(Box<dyn Study + '_>, usize, usize)> = studies(problem)
        .into_iter()
        .map(|s| {
            let commands = s.commands(model).len();
            let per = s.units_per_command(&shape);
            (s, commands, per)
        })
        .collect();
    let per: Vec<usize> = work
        .iter()
        .flat_map(|(_, commands, per)| std::iter::repeat_n(*per, *commands))
        .collect();
    let values = crate::shard::gather_units(shards, index, &per)?;
    let mut rest = &values[..];
    for (study, commands, _) in &work {
        let (mine, after) = rest.split_at(*commands);
        study.assemble(&shape, mine, model);
        rest = after;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// figure11-hw01 with every study and one exported design.
    fn everything() -> Problem {
        let mut v: serde_json::Value =
            serde_json::from_str(include_str!("../problems/figure11-hw01.json")).unwrap();
        v["robustness"]["monte_carlo"] =
            serde_json::json!({"samples": 20, "seed": 7, "depth": {"normal": 0.1}});
        v["frontier"] = serde_json::json!({"tau": {"range": [1.4, 2.0], "points": 3}});
        v["designs"][2]["export"] = serde_json::json!({"rate_hz": 100});
        crate::problem::load_problem(&v.to_string()).unwrap().into()
    }

    #[test]
    fn the_registry_lists_every_file_in_writing_order() {
        // The files as the README names them, in the order psc has always written them.
        let n = "figure11-hw01";
        let mut expected: Vec<String> = [
            ".json",
            ".md",
            ".csv",
            "-command.svg",
            "-sweeps.csv",
            "-robustness.svg",
            "-frontier.csv",
            "-frontier.svg",
            "-monte-carlo.csv",
            "-monte-carlo.svg",
        ]
        .iter()
        .map(|s| format!("{n}{s}"))
        .collect();
        for tau in ["1.4", "1.6", "1.8", "2.0"] {
            expected.push(format!("{n}-grid-smooth-tau{tau}.svg"));
        }
        expected.push(format!("{n}-smooth-tau1.8-trajectory.csv"));
        assert_eq!(output_files(&everything()), expected);
        // Without studies or exports: the four files every problem writes.
        let mut plain = everything();
        plain.robustness = None;
        plain.frontier = None;
        plain.designs[2].export = None;
        assert_eq!(output_files(&plain), expected[..4]);
        assert!(planned_files(&plain).iter().all(|f| f.design.is_none()));
        // ALL is the writing order, and every kind is planned for `everything`.
        let kinds: Vec<OutputFile> = planned_files(&everything())
            .iter()
            .map(|f| f.kind)
            .collect();
        let mut deduped = kinds.clone();
        deduped.dedup();
        assert_eq!(deduped, OutputFile::ALL);
    }

    #[test]
    fn the_studies_come_in_unit_order() {
        let p = everything();
        let files: Vec<Vec<OutputFile>> = studies(&p).iter().map(|s| s.files()).collect();
        assert_eq!(files.len(), 2, "the robustness block and the frontier");
        assert_eq!(files[0][0], OutputFile::SweepsCsv);
        assert_eq!(files[1], [OutputFile::FrontierCsv, OutputFile::FrontierSvg]);
    }
}
