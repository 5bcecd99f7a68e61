"""A learning study from one YAML grid: train every row x seed, evaluate, tabulate with CIs.

    majppo study configs/study/mission.yaml [--out runs/study] [--jobs J] [--workers W]
                 [--rows ROW ...] [--seeds S ...] [--no-train] [--progress] [--json -]

The grid (``configs/study/*.yaml``) names a training config, the seeds, the evaluation episodes and
the rows, each a list of ``--set`` overrides of that config:

    name: mission
    config: configs/train/mission.yaml
    seeds: [1, 2, 3, 4, 5]
    validation: {seed: 5000, episodes: 50}   # for choosing settings
    test: {seed: 1000, episodes: 100}        # held out: reported, never tuned on
    baseline: true                           # the scripted baseline on the same episodes
    rows:
      mission: []
      lstm: [model.arch=lstm]
    table: [return, E_d, success]            # optional: the columns (default the formation metrics;
                                             # also the training figures, TRAINING)
    compare: [[mission, lstm]]               # optional: probability of improvement of each pair
    curve: {y: return, x: env_steps}         # optional: an eval.csv column against env_steps or episodes
    train_curve: {y: return, x: env_steps, window: 20}  # optional: a metrics.csv column (the training
                                             # episodes'), its means over blocks of `window` iterations
    runs: mission                            # optional: the run directory OUT/RUNS/ (default NAME), to
                                             # share the runs of another grid's rows of the same name
                                             # (and the figures RUNS.json keeps of them)
    evaluate: {name: jsbsim, set: [env.backend=jsbsim]}  # optional: the runs (and the baseline)
                                             # judged in the env these env overrides make, their
                                             # evaluations kept as PART-NAME.json beside the others
    extends: {mission: mission_400}          # optional: a row's runs start from the finished runs of a
                                             # row that differs from it only in fewer train.iterations
                                             # (and a ppo.lr_decay that starts after them); their
                                             # curves begin as the base's (kept when its runs are gone)
    growth: [collision, success, E_d]        # optional: NAME_growth.png, these metrics of the rows
                                             # (one configuration at growing budgets) against their
                                             # env steps, mean and 95 % CI band, the baseline a line
    part: validation                         # optional: the episodes the tables show (default test;
                                             # validation for a grid that chooses a setting)
    gap: true                                # optional, with runs: GRID: the per-seed differences
                                             # of this grid's evaluations less GRID's of the same
                                             # runs (another env: the sim-to-sim gap), with CIs

It outlives a session: a run whose evaluation is written is skipped (an evaluation on other
episodes than the grid's, written before its set changed, is made again), a run with a checkpoint is
resumed from it (``majppo train --resume``), so the study can be killed and started again at any
point. An ``extends`` row's run starts as a copy of its base row's finished run of the same seed,
resumed from its last checkpoint: resume is exact, so it is the run trained from the start (tested),
for the cost of the extra iterations. Runs live in their own process groups: SIGINT or SIGTERM to
the study (or the study's death, on Linux) sends each running ``majppo train`` one SIGTERM, on
which it checkpoints and stops. Runs fill the machine: ``--jobs`` runs at once (default: CPU
count // ``--workers``), each with ``--workers`` rollout workers (default 1).

Outputs, in ``docs/results/`` (small, committed): ``NAME.json`` (per run and per row: every metric
on both episode sets, mean and 95 % stratified-bootstrap CI over seeds from rliable, the IQM of the
return, the probability of improvement of each ``compare`` pair per column, wall times and the
machine), ``NAME.md`` (the test tables), ``NAME_curves.png`` (evaluation
return against env steps, mean and range over seeds) and, if the grid names a ``train_curve``,
``NAME_train_curves.png`` (the training episodes' figure); the block between
``<!-- study:NAME -->`` and ``<!-- /study:NAME -->`` of the docs page that holds it (``docs/*.md``)
is replaced by the table (only when the results go there: ``--results`` elsewhere, for a probe,
leaves the pages alone). The README holds no study table and is never written. A bootstrap takes
seconds: the figures of per-seed values the last ``NAME.json`` holds are taken from it (``Stats``),
and the others are computed ``--jobs`` at once.
A run is its resolved config and scenario (``study.key``), however a value reached it: from the
scenario file or an override. The JSON keeps a digest of it per row (``row_key``) and the row's
learning curves, so a row whose runs are not on the machine that tabulates (a fresh clone) keeps
the figures the last ``NAME.json`` holds for the same configuration and held-out episodes, under
whichever row name (``earlier_row``), and a row with runs of some of its seeds here joins them
with the figures the JSON holds for its other seeds, each seed's machine named (``merge_rows``).

The modules, one concern each: ``grid`` (the grid's keys and what a run of a row is), ``runner``
(the runs' processes, locks, resume, the baseline), ``runs`` (what a run directory holds),
``summary`` (the figures, with majppo.stats), ``report`` (tables, figures, docs blocks) and ``cli``
(``majppo study``).
"""

import importlib

# the public names, each from its module, imported when first asked for: ``majppo study``'s parser
# (majppo.cli) imports this package, and the figures' modules (numpy, ...) wait for the study's run
_NAMES = {
    "CURVES": "grid",
    "DOCS": "report",
    "LOWER_IS_BETTER": "grid",
    "RESULTS": "grid",
    "ROOT": "grid",
    "STATS": "summary",
    "Stats": "summary",
    "StudyError": "grid",
    "TABLE": "grid",
    "TRAINING": "grid",
    "TRAIN_WINDOW": "grid",
    "add_arguments": "cli",
    "check_run_dir": "grid",
    "comparisons": "summary",
    "curve_of": "runs",
    "curves": "report",
    "earlier_row": "summary",
    "eval_file": "runs",
    "eval_points": "runs",
    "evaluated": "runs",
    "finished": "runs",
    "gaps": "summary",
    "growth": "report",
    "head_of_curve": "runs",
    "learning_curves": "runs",
    "load_grid": "grid",
    "main": "cli",
    "markdown": "report",
    "merge_rows": "summary",
    "merge_summaries": "summary",
    "other_baselines": "summary",
    "row_key": "grid",
    "run": "cli",
    "run_key": "grid",
    "run_one": "runner",
    "same_run": "grid",
    "same_test": "grid",
    "scripted_baseline": "runner",
    "summarize": "summary",
    "summarize_training": "summary",
    "tabulate": "summary",
    "training_return": "runs",
    "update_docs": "report",
}
__all__ = sorted(_NAMES)


def __getattr__(name: str):
    if name in _NAMES:
        return getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
