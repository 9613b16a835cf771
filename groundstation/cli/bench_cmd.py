"""`gs bench ...`: the benchmarks that reproduce the paper's tables (EVALUATION.md), one module per experiment.

Each writes DIR/NAME.json and DIR/NAME.md (default DIR: results/) and says where.
The full protocol is the default; the flags shrink it for a quick look.
"""

from __future__ import annotations

import typer

from groundstation.cli.bench_collision_cmd import collision, cvar, pool
from groundstation.cli.bench_coverage_cmd import coverage
from groundstation.cli.bench_formation_cmd import formation, healing
from groundstation.cli.bench_mission_cmd import fixedwing, sysu
from groundstation.cli.bench_planner_cmd import planner
from groundstation.cli.bench_wallclock_cmd import wallclock_bench

# add_completion off: `gs` loads this group on demand as a command of its own (groundstation/cli/main.py)
app = typer.Typer(help="Benchmarks that reproduce the paper's tables; results go to DIR/NAME.json and DIR/NAME.md.",
                  no_args_is_help=True, add_completion=False)
app.command("formation")(formation)  # Experiment 1
app.command("healing")(healing)  # Experiment 2
app.command("planner")(planner)  # planner speed
app.command("collision")(collision)  # Experiment 3
app.command("cvar")(cvar)  # Experiment 4
app.command("pool")(pool)  # Experiments 3 and 4 flown in parts
app.command("sysu")(sysu)  # Experiment 5
app.command("fixedwing")(fixedwing)  # Experiment 6
app.command("coverage")(coverage)  # the metric's reference arrangements
app.command("wallclock")(wallclock_bench)  # the runtime's wall-clock target
