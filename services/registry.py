"""What every kind of participant consumes: ``(topic, producer kind)`` pairs.

The topic table in docs/topics.md is the human-readable form of this.
"""

INPUTS: dict[str, tuple[tuple[str, str], ...]] = {
    "building_pool": (("weather", "orchestrator"), ("commands", "controller")),
    "pv": (("weather", "orchestrator"),),
    "grid": (("houses", "building_pool"), ("pv", "pv")),
    "controller": (("houses", "building_pool"), ("grid", "grid"), ("weather", "orchestrator")),
    "recorder": (
        ("weather", "orchestrator"),
        ("houses", "building_pool"),
        ("pv", "pv"),
        ("grid", "grid"),
        ("flex", "controller"),
    ),
}


def inputs_of(scenario: dict, kind: str) -> tuple[tuple[str, str], ...]:
    """What a participant of ``kind`` consumes in ``scenario`` (none for a kind not in
    :data:`INPUTS`, such as the orchestrator): :data:`INPUTS`, less the
    controller's commands for the pools where the strategy is ``"none"`` (Cases 1 and 2), and
    with the controller's ``flex`` report for the grid where the regulator lets the load
    flexibility go first (``grid.svr.coordination = "flexibility_first"``, Case 3).

    That strategy never commands (every unit left to its thermostat, every house on its own
    setpoint), which a pool takes the same as no commands message at all. Without the input
    the pools do not wait for the controller of the minute before: the chain pools -> grid ->
    controller becomes a pipeline (the pools step k+1 while the grid solves k and the
    controller sorts k-1), with the same results.
    """
    if kind == "building_pool":
        from pvcosim.control.enforce import strategy_of

        if strategy_of(scenario) == "none":
            return tuple(i for i in INPUTS[kind] if i[0] != "commands")
    if kind == "grid":
        svr = scenario["grid"]["svr"]
        if svr["enabled"] and svr.get("coordination") == "flexibility_first":
            # the controller's report of the step before: whether its flexibility is
            # exhausted (the regulator lets it go first)
            return (*INPUTS[kind], ("flex", "controller"))
    return INPUTS.get(kind, ())


# What every kind publishes: ``data/<topic>/<its name>`` (besides ``ctl/report/<its name>``;
# the orchestrator also ``ctl/tick``, ``ctl/stop`` and ``ctl/status``). The router's access
# control lets each participant put on these keys only (pvcosim/bus/security.py).
OUTPUTS: dict[str, tuple[str, ...]] = {
    "orchestrator": ("weather",),
    "building_pool": ("houses",),
    "pv": ("pv",),
    "grid": ("grid",),
    "controller": ("flex", "commands"),
    "recorder": (),
}

# Python module that runs each kind as a process.
MODULES = {
    "orchestrator": "pvcosim.services.orchestrator",
    "recorder": "pvcosim.services.recorder",
    "building_pool": "pvcosim.services.building_pool",
    "pv": "pvcosim.services.pv",
    "grid": "pvcosim.services.grid",
    "controller": "pvcosim.services.controller",
}
