"""``irmt simulate PLAN.json --out DIR``: execute a plan in MuJoCo and judge the task.

Writes ``DIR/sim.json`` (schema "irmt.sim/1", docs/sim.md), ``DIR/sim.html`` (the replay) and
the plots. Exit 0: task completed; 1: ran, task failed (sim.json says which rule and why);
2: bad input (a failed plan, no object, a mesh that will not compile): nothing written.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from irmt.cli._common import console, fail


def register(app: typer.Typer) -> None:
    @app.command("simulate")
    def simulate_cmd(
        plan: Annotated[
            Path, typer.Argument(metavar="PLAN.json", help="A plan.json written by `irmt plan`.")
        ],
        out: Annotated[Path, typer.Option(help="Folder for sim.json, sim.html and the plots.")],
        grasp: Annotated[
            str, typer.Option(help="auto (fingers when the URDF has them), fingers or attachment.")
        ] = "auto",
        html: Annotated[bool, typer.Option(help="Write sim.html (the replay page).")] = True,
        plots: Annotated[bool, typer.Option(help="Write the PNG plots.")] = True,
    ) -> None:
        """Execute PLAN in physics (MuJoCo): exit 0 task completed, 1 task failed, 2 bad input."""
        from rich.table import Table

        from irmt.sim import SimOptions, load_fixture, save_sim, simulate
        from irmt.viz.errors import PlanInputError
        from predictor import jsonfile
        from retarget.errors import PlanningError
        from robots import RobotError

        try:
            data = jsonfile.read_json(plan, what="plan file", error=PlanInputError)
        except PlanInputError as exc:
            fail(f"{exc}; give the file `irmt plan` wrote")
        try:
            opts = SimOptions(grasp=grasp)
            fixture = load_fixture(data) if isinstance(data, dict) and data.get("success") else None
            result = simulate(data, opts, fixture=fixture)
        except (PlanningError, RobotError) as exc:
            fail(f"{plan}: {exc}")
        files = [save_sim(result, out)]
        if html or plots:
            from irmt.sim.replay import write_replay

            files += write_replay(result, fixture, out, html=html, plots=plots)
        s = result.summary
        table = Table(
            title=f"{data.get('robot')}: {s['command']['motion']} {s['command']['object']}"
            f" ({s['points']} points) in MuJoCo {s['mujoco_version']}"
        )
        table.add_column("quantity")
        table.add_column("value", justify="right")
        ok = "[green]yes[/green]" if s["task_completed"] else "[red]no[/red]"
        table.add_row("task completed", ok)
        table.add_row("rule", s["task_rule"])
        table.add_row(
            "measure / required",
            f"{s['task_measure']:.4g} / {s['task_required']:.4g} {s['task_unit']}",
        )
        if s.get("failure_reason"):
            table.add_row("reason", s["failure_reason"])
        table.add_row("grasp", s["grasp"])
        table.add_row("unintended contacts", str(len(s["unintended_contacts"])))
        table.add_row("peak contact force \\[N]", f"{s['peak_contact_force']:.1f}")
        table.add_row("grasp slip \\[mm]", f"{1e3 * s['grasp_slip']:.1f}")
        table.add_row("max joint error \\[rad]", f"{s['max_joint_error']:.4f}")
        table.add_row("max tool error \\[mm]", f"{1e3 * s['max_tool_error']:.1f}")
        table.add_row("real-time factor", f"{s['real_time_factor']:.1f}")
        for p in files:
            table.add_row("wrote", str(p))
        console.print(table)
        if not s["task_completed"]:
            raise typer.Exit(1)
