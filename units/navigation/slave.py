"""FMU slave of the navigation unit: a thin shell over :mod:`.model`."""
from proxops.units.common.fmu_slave import Param, Port, UnitSlave

from .model import PARAMETERS, Navigation


class NavigationSlave(UnitSlave):
    slot = "navigation"
    parameters = [Param(p.name, p.default, unit=p.unit, description=p.description,
                        type="Integer" if type(p.default) is int else None)
                  for p in PARAMETERS]
    extra_outputs = [
        Port("ge_valid", type="Boolean", description="G/E filter running"),
        Port("att_valid", type="Boolean", description="chaser attitude fixed by the star tracker at least once"),
        Port("cs_n_rejected", type="Integer", description="body-camera frames rejected so far (gate, latency)"),
        Port("as_n_rejected", type="Integer", description="arm-camera frames and FK updates rejected so far"),
    ]

    def setup(self, p):
        self.model = Navigation(p)

    def initial(self, t, u):
        return self.model.initial(t, u)

    def step(self, t, dt, u):
        return self.model.step(t, dt, u)
