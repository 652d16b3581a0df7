"""Building pool service: a set of houses, their FMUs and their thermostats on the bus.

Each step k: take the weather of k and the controller's commands of k-1 (none where the
strategy is ``"none"``, or the controller did not act at k-1:
:func:`pvcosim.interfaces.inputs_of`, :meth:`pvcosim.schedule.Schedule.acts_at`), step the pool's
houses (:class:`pvcosim.houses.pool.HousePool`) and publish their state. A pool may hold any
subset of the houses; every random draw is keyed by (seed, house id), so a house behaves the
same in whichever pool or host it runs.
"""

from __future__ import annotations

from pvcosim.bus.entry import service_main
from pvcosim.bus.lockstep import Participant
from pvcosim.houses.pool import HousePool


class BuildingPool(Participant):
    kind = "building_pool"
    pool: HousePool | None = None

    def setup(self) -> None:
        # A resumed run takes its houses' state from the checkpoint: no pre-warming.
        self.pool = HousePool(
            self.plan.scenario,
            self.spec["houses"],
            self.plan.house_bus,
            prewarm=self.plan.checkpoints.resume_step is None,
        )

    def step(self, k, inputs):
        weather = inputs["weather"]["orchestrator"]
        # None: no commands yet (the first step), none sent at k-1 (the controller acts once a
        # period), or none in this run (interfaces.inputs_of)
        commands = next(iter(inputs.get("commands", {}).values()), None)
        return {"houses": self.pool.step(k, weather, commands)}

    def checkpoint_state(self):
        return self.pool.state()

    def restore_state(self, states) -> None:
        self.pool.set_state(states)

    def close(self) -> None:
        if self.pool is not None:
            self.pool.close()


def main(argv=None) -> int:
    return service_main(BuildingPool, argv)
