"""``pvcosim cases``: the paper's five cases (Table 1) over seeds and weather days, with the paper.

Every case of deploy/scenarios/case1.toml ... case5.toml is run for every seed and weather day
asked for (an ensemble; by default one seed and the scenario's own day), each run its own
``pvcosim run`` process set (every service its own process), several runs at once if
``jobs > 1``. Results go to ``DIR/runs/<day>/seed-<seed>/<case>/`` as they finish, and
``DIR/summary.json`` (``{"runs": [{"case", "seed", "day", "metrics", "quantities"}]}``, the
metrics.json keys and the quantities the paper reports) is rewritten after every run, so an
interrupted ensemble keeps what it computed and a second call resumes it (a finished run with
the same scenario is not run again). ``DIR/comparison.md`` puts each quantity as median
[min-max] over the runs beside the paper and says, for each of the paper's effects, in how many
(day, seed) pairs it holds. Figures: the paper's figures of the first day and seed
(``DIR/figures``, ``DIR/runs/<day>/seed-<seed>/<case>/figures``) and the spread of the
headline quantities over the ensemble (``DIR/figures/ensemble.png``).

The package: :mod:`~pvcosim.cases.paper` (the cases and the paper's figures),
:mod:`~pvcosim.cases.quantities` (one run's numbers), :mod:`~pvcosim.cases.run` (the ensemble's
runs and ``summary.json``), :mod:`~pvcosim.cases.compare` (``comparison.md`` and the paper's
effects) and :mod:`~pvcosim.cases.figures`.
"""

from pvcosim.cases.compare import comparison_markdown, effect_results, side_by_side_markdown
from pvcosim.cases.figures import compare_figures, draw_figures, ensemble_figure
from pvcosim.cases.paper import CASES, PAPER, QUANTITIES, scenario_dir
from pvcosim.cases.quantities import (
    case_summary,
    flexibility_use,
    tap_moves_taken_apart,
    zone_excursion_by_cause,
)
from pvcosim.cases.run import (
    Day,
    calibrate_loading,
    default_jobs,
    parse_day,
    parse_seeds,
    plan_runs,
    run_ensemble,
)

__all__ = [
    "CASES",
    "PAPER",
    "QUANTITIES",
    "Day",
    "calibrate_loading",
    "case_summary",
    "compare_figures",
    "comparison_markdown",
    "default_jobs",
    "draw_figures",
    "effect_results",
    "ensemble_figure",
    "flexibility_use",
    "parse_day",
    "parse_seeds",
    "plan_runs",
    "run_ensemble",
    "scenario_dir",
    "side_by_side_markdown",
    "tap_moves_taken_apart",
    "zone_excursion_by_cause",
]
