"""The study map: the robot base marker wears no outcome colour and is named in the legend."""

from __future__ import annotations


def test_study_map_base_marker_is_no_outcome_colour():
    from matplotlib.colors import to_hex

    from irmt.reach.maps import OUTCOME_COLOURS, plot_map
    from irmt.reach.results import COLUMN_TYPES

    zero = {float: 0.0, int: 0, bool: False}
    base = {k: zero.get(t, "") for k, t in COLUMN_TYPES.items()}
    rows = [
        dict(
            base,
            robot="panda",
            command="pull open drawer",
            distance=d,
            height=0.1,
            bearing=0.0,
            points=32,
            success=ok,
            task_success=ok,
            fidelity=0.0,
            status="ok",
        )
        for d, ok in ((0.5, True), (0.6, False))
    ]
    fig = plot_map(rows, title="panda: pull open drawer")
    bases = [p for ax in fig.axes for p in ax.patches if p.get_gid() == "robot_base"]
    assert bases
    outcome = {c.lower() for c in OUTCOME_COLOURS.values()}
    for p in bases:
        assert to_hex(p.get_facecolor()) not in outcome and to_hex(p.get_edgecolor()) == "#000000"
    labels = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert "robot base" in labels
