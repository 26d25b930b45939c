"""From a scenario to a checked system: FMUs opened, connections expanded and
checked, the data paths between instances pre-built, the step order fixed.

Everything here happens before time zero, so that a wrong name, a unit that does
not fit or an algebraic loop is reported in one clear message before any FMU runs.
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from . import catalog, slotnames, unitdefs
from .errors import ConnectionError_, FmuLoadError, ScenarioError
from .fmu import Element, FmuFile, Instance, ValueBlock, kind_of
from .scenario import Scenario


def _stderr_info(msg: str):
    import sys
    print(f"info: {msg}", file=sys.stderr)


@dataclass
class Link:
    """One scalar connection after expansion and checking."""

    src: str  # instance
    src_el: Element
    dst: str
    dst_el: Element
    factor: float = 1.0
    offset: float = 0.0
    text: str = ""
    mapping: dict | None = None  # SSP mapping transformation (source value -> destination value)


@dataclass
class Feed:
    """All links from one source output block into one destination input block,
    as index arrays, so one transfer is one numpy expression."""

    src_node: "Node"
    src_block: ValueBlock
    src_index: np.ndarray
    dst_index: np.ndarray
    factor: np.ndarray | None
    offset: np.ndarray | None
    src_prev: np.ndarray | None = None  # the source block's previous-values snapshot
    lookup: object = None  # SSP Boolean/Integer/Enumeration mapping: values -> values


@dataclass
class Node:
    """An instance inside the running system, with its buffers."""

    instance: Instance
    spec: object
    inputs: list = field(default_factory=list)  # ValueBlocks
    outputs: list = field(default_factory=list)  # ValueBlocks
    feeds: dict = field(default_factory=dict)  # id(input block) -> [Feed]
    prev: list = field(default_factory=list)  # snapshot of each output block's values
    t_cur: int = 0  # ticks the current output values refer to
    t_prev: int = 0
    next_due: int = 0
    #: a step whose outputs are still being computed in the instance's own process
    #: (engine.Master.step_until): (start tick, end tick, record slot or None, the
    #: recorder's arrival count at the launch), else None
    in_flight: tuple | None = None
    recorded: list = field(default_factory=list)  # (name, block, index, kind)
    names: object = None  # slotnames.NameMap: contract names <-> the FMU's names
    channel_metadata: dict = field(default_factory=dict)  # recorded contract name -> FMU name
    #: FMU parameter -> the value the master sets for this run (contract side channels)
    side_values: dict = field(default_factory=dict)

    @property
    def name(self):
        return self.instance.name


class System:
    def __init__(self, scenario: Scenario, safety_check=None, info=_stderr_info, watch=None):
        self.scenario = scenario
        # the run's Interrupts: an isolated instance ends its own waits on their signals/limits
        self._watch = watch
        self.files: dict = {}  # path -> FmuFile (one per archive, shared by instances)
        self.nodes: dict[str, Node] = {}
        self.links: list[Link] = []
        self.warnings: list[str] = list(getattr(scenario, "load_warnings", []))  # e.g. from an SSP
        self.info: list[str] = []  # what was adapted to the units plugged in (dropped optional ports)
        self._info_out = info
        #: instance -> its slot contract (None: an FMU outside any slot, addressed by its own names)
        self.contracts: dict = {}
        #: (instance, contract port) -> why the signal is absent: optional ports the unit lacks
        self.unavailable: dict[tuple[str, str], str] = {}
        self._safety_check = safety_check
        try:
            self._open_instances()
            self._slot_names()
            self._expand_connections()
            self.order = self._step_order()
            self.loops = self._algebraic_loops()
            self._check_stop_time()
        except Exception:
            self.close()  # no extracted FMU left behind by a scenario refused before time zero
            raise

    # -- opening ------------------------------------------------------------
    def _open_instances(self):
        sc = self.scenario
        known = None
        for name, spec in sc.instances.items():
            for unit in spec.replacement_tuning:
                known = known if known is not None else {u["name"] for u in catalog.all_units()}
                if unit not in known:
                    raise ScenarioError(f"replacement_tuning names unit '{unit}', which no "
                                        "catalog has", file=sc.path, instance=name,
                                        variable=f"replacement_tuning.{unit}",
                                        hint=f"known units: {', '.join(sorted(known))}")
            if spec.unit:
                path = catalog.fmu_for_unit(spec.unit, spec.fmi_version)
            else:
                path = sc.resolve_fmu_path(spec)
            key = str(path.resolve()) if path.exists() else str(path)
            if key not in self.files:
                try:
                    self.files[key] = FmuFile(path, safety_check=self._safety_check)
                except FmuLoadError as exc:
                    exc.instance = name
                    raise FmuLoadError(exc.message, file=exc.file, instance=name) from None
            fmu = self.files[key]
            structural = fmu.structural_values(
                {spec.map.get(k, k): v for k, v in spec.parameters.items()},
                instance=name, file=sc.path)
            if structural:  # sizes of arrays may change: this instance's own FmuFile
                skey = (key, tuple(sorted(structural.items())))
                if skey not in self.files:
                    self.files[skey] = FmuFile(path, safety_check=self._safety_check,
                                               structural=structural)
                fmu = self.files[skey]
            # an isolated instance has a process of its own: only in-process ones count
            if not spec.isolate and fmu.n_instances and fmu.md.coSimulation is not None and \
                    fmu.md.coSimulation.canBeInstantiatedOnlyOncePerProcess:
                raise ScenarioError("this FMU can be instantiated only once per process",
                                    file=path, instance=name,
                                    hint="isolate = true runs an instance in a process of its own")
            interface = _interface(fmu, spec, self.scenario.path)
            if interface == "me":
                from .me import MEInstance, integrator_options
                integrator_options(spec.integrator, file=self.scenario.path, instance=name)
            if spec.isolate:
                from .isolation import IsolatedInstance
                inst = IsolatedInstance(name, fmu, spec.step_ticks, interface, spec.integrator,
                                        watch=self._watch)
            elif interface == "me":
                inst = MEInstance(name, fmu, spec.step_ticks, spec.integrator)
            else:
                inst = Instance(name, fmu, spec.step_ticks)
            fmu.n_instances += 0 if spec.isolate else 1  # instances in the master's process
            self.nodes[name] = Node(instance=inst, spec=spec)
            self._check_parameters(name, spec, fmu)

    def _check_parameters(self, name, spec, fmu):
        missing = []
        names = slotnames.NameMap(spec.map)
        for ref in list(spec.parameters):
            fmu_ref = names.to_fmu(ref)
            if fmu.elements(fmu_ref) is not None:
                continue
            if not spec.replaced:
                raise ScenarioError("parameter/start value for a variable the FMU does not have",
                                    file=self.scenario.path, instance=name, variable=ref,
                                    hint=_suggest(fmu_ref, fmu))
            if ref in spec.tuning:  # written for this very unit: a typo, not a mismatch
                raise ScenarioError(f"replacement_tuning.{spec.unit} value for a variable the "
                                    "unit does not have", file=self.scenario.path,
                                    instance=name, variable=ref, hint=_suggest(fmu_ref, fmu))
            missing.append(ref)  # a replacement without this value keeps its own default
            del spec.parameters[ref]
        if spec.dropped_parameters or missing:
            parts = []
            if spec.dropped_parameters:
                parts.append(f"tuning for the unit it replaced ({', '.join(spec.dropped_parameters)})")
            if missing:
                parts.append(f"values the replacement does not have ({', '.join(missing)})")
            self.warnings.append(f"instance '{name}' was replaced: not applied: "
                                 + "; ".join(parts))
        for ref in spec.units:
            if fmu.elements(names.to_fmu(ref)) is None:
                raise ScenarioError("unit declared for a variable the FMU does not have",
                                    file=self.scenario.path, instance=name, variable=ref)

    def element_unit(self, node_name: str, el: Element):
        spec = self.nodes[node_name].spec
        base = el.name.split("[")[0]
        for key in (el.name, base):
            for scen_name, fmu_name in [(k, spec.map.get(k, k)) for k in spec.units]:
                if fmu_name == key or scen_name == key:
                    return spec.units[scen_name]
        return el.unit

    # -- connections --------------------------------------------------------
    def _slot_names(self):
        """Contracts of the instances, consumers checked against them, absent optional ports."""
        sc = self.scenario
        for name, node in self.nodes.items():
            node.names = slotnames.NameMap(node.spec.map)
            self.contracts[name] = slotnames.contract_of(node.spec, sc.path)
        slotnames.check_consumers(sc, self.contracts)
        for name, contract in self.contracts.items():
            if contract is None:
                continue
            for port in contract.ports:
                if port.optional and port.causality != "parameter" and \
                        self.fmu_elements(name, port.name) is None:
                    self.unavailable[(name, port.name)] = f"instance {name} has no {port.name}"
        # what report.py and the live observers read (the scenario carries it to them)
        sc.unavailable = dict(self.unavailable)
        sc.unavailable_consumers = slotnames.unavailable_by_consumer(sc, self.unavailable)

    def set_side_channel(self, inst: str, kind: str, value: str, role: str) -> bool:
        """Set the String parameter the instance's slot contract marks
        ``side_channel = kind`` to ``value`` for this run; False when the instance's
        unit lacks that (optional) parameter. ``role`` (the scenario table asking)
        names the refusal of an instance whose contract has no such channel."""
        if inst not in self.nodes:
            raise ScenarioError(f"{role}: no instance '{inst}'", file=self.scenario.path,
                                instance=inst)
        contract = self.contracts.get(inst)
        port = next((p for p in contract.parameters if p.side_channel == kind), None) \
            if contract is not None else None
        if port is None:
            what = f"slot '{contract.slot}'" if contract is not None else "an FMU outside any slot"
            raise ScenarioError(f"{role}: '{inst}' is {what}, whose contract declares no "
                                f"{kind} side channel (a String parameter with side_channel "
                                f"= \"{kind}\")", file=self.scenario.path, instance=inst)
        if self.fmu_elements(inst, port.name) is None:
            return False
        node = self.nodes[inst]
        node.side_values[node.names.to_fmu(port.name)] = value
        return True

    def _note(self, msg: str):
        self.info.append(msg)
        if self._info_out is not None:
            self._info_out(msg)

    def fmu_elements(self, inst: str, var: str) -> list[Element] | None:
        """The FMU elements behind a contract name (port or element) of an instance,
        through its mapping, element by element where single elements are mapped."""
        node = self.nodes[inst]
        names = node.names
        fmu = node.instance.fmu
        contract = self.contracts.get(inst)
        base, idx = slotnames.split_element(var)
        if idx is None and contract is not None and contract.has_port(var):
            port = contract.port(var)
            if port.size > 1 and any(f"{var}[{i}]" in names.forward for i in range(1, port.size + 1)):
                out = []
                for i in range(1, port.size + 1):
                    els = fmu.elements(names.to_fmu(f"{var}[{i}]"))
                    if els is None or len(els) != 1:
                        return None
                    out += els
                return out
        return fmu.elements(names.to_fmu(var))

    def _resolve(self, inst: str, var: str, text: str, role: str) -> list[Element] | None:
        """The elements of one connection end; None if it is an optional port the
        instance's unit does not have (the connection is then dropped)."""
        if inst not in self.nodes:
            raise ConnectionError_(f"connection {text!r}: no instance '{inst}' in the scenario",
                                   file=self.scenario.path, instance=inst)
        node = self.nodes[inst]
        els = self.fmu_elements(inst, var)
        if els is None:
            if (inst, slotnames.split_element(var)[0]) in self.unavailable:
                return None
            fmu_var = node.names.to_fmu(var)
            raise ConnectionError_(f"connection {text!r}: the {role} variable does not exist",
                                   file=self.scenario.path, instance=inst, variable=var,
                                   hint=_suggest(fmu_var, node.instance.fmu))
        return els

    def _expand_connections(self):
        sc = self.scenario
        driven = {}
        for con in sc.connections:
            srcs = self._resolve(con.src_instance, con.src_var, con.text, "source")
            dsts = self._resolve(con.dst_instance, con.dst_var, con.text, "destination")
            if srcs is None or dsts is None:
                inst, var = (con.src_instance, con.src_var) if srcs is None else \
                    (con.dst_instance, con.dst_var)
                self._note(f"connection {con.text!r} dropped: instance '{inst}' has no "
                           f"{var} (an optional port of slot '{self.contracts[inst].slot}')")
                continue
            if len(srcs) != len(dsts):
                raise ConnectionError_(
                    f"connection {con.text!r}: source has {len(srcs)} element(s), destination "
                    f"{len(dsts)}", file=sc.path, instance=con.dst_instance, variable=con.dst_var)
            for s, d in zip(srcs, dsts):
                self._check_link(con, s, d)
                key = (con.dst_instance, *_key(d))
                if key in driven:
                    raise ConnectionError_(f"connection {con.text!r}: '{d.name}' is already driven "
                                           f"by {driven[key]!r}", file=sc.path,
                                           instance=con.dst_instance, variable=d.name)
                driven[key] = con.text
                f, o = self._conversion(con, s, d)
                mapping = None
                transform = getattr(con, "transform", None)
                if transform is not None:
                    from .ssp import link_transformation
                    f, o, mapping = link_transformation(self, con, s, d, f, o, transform)
                self.links.append(Link(con.src_instance, s, con.dst_instance, d, f, o, con.text,
                                       mapping))

    def _check_link(self, con, s: Element, d: Element):
        path = self.scenario.path
        if s.variable.causality not in ("output",):
            raise ConnectionError_(
                f"connection {con.text!r}: source '{s.name}' has causality "
                f"'{s.variable.causality}', a connection must start at an output",
                file=path, instance=con.src_instance, variable=s.name)
        if d.variable.causality not in ("input", "parameter"):
            raise ConnectionError_(
                f"connection {con.text!r}: destination '{d.name}' has causality "
                f"'{d.variable.causality}', a connection must end at an input",
                file=path, instance=con.dst_instance, variable=d.name)
        if d.variable.causality == "parameter" and d.variable.variability != "tunable":
            raise ConnectionError_(f"connection {con.text!r}: destination '{d.name}' is a fixed "
                                   "parameter; only inputs and tunable parameters can be driven",
                                   file=path, instance=con.dst_instance, variable=d.name)
        ks, kd = s.kind, d.kind
        if ks == kd == "other" and s.variable.type == d.variable.type:
            # the types agree: what is missing is this master's exchange of them
            raise ConnectionError_(
                f"connection {con.text!r}: {s.variable.type} connections are not supported "
                "by this master (it exchanges Real/Float, Integer and Boolean values)",
                file=path, instance=con.dst_instance, variable=d.name)
        if ks != kd or ks == "other":
            raise ConnectionError_(
                f"connection {con.text!r}: type mismatch, {s.variable.type} -> {d.variable.type}",
                file=path, instance=con.dst_instance, variable=d.name)

    def _conversion(self, con, s: Element, d: Element):
        if s.kind != "real":
            return 1.0, 0.0
        su, du = self.element_unit(con.src_instance, s), self.element_unit(con.dst_instance, d)
        sfmu = self.nodes[con.src_instance].instance.fmu
        dfmu = self.nodes[con.dst_instance].instance.fmu
        conv = unitdefs.conversion(su, sfmu.units, du, dfmu.units)
        if conv is None:
            raise ConnectionError_(
                f"connection {con.text!r}: unit mismatch, '{s.name}' is in {su!r} and "
                f"'{d.name}' in {du!r}, which do not convert", file=self.scenario.path,
                instance=con.dst_instance, variable=d.name)
        return conv

    # -- order and loops ----------------------------------------------------
    def _step_order(self) -> list[str]:
        sc = self.scenario
        names = list(self.nodes)
        if sc.order:
            missing = set(names) - set(sc.order)
            unknown = set(sc.order) - set(names)
            if unknown or missing:
                raise ScenarioError(f"[scenario] order: unknown {sorted(unknown)}, "
                                    f"missing {sorted(missing)}", file=sc.path)
            return list(sc.order)
        # Kahn's algorithm on the instance graph. A feedback cycle is broken at the
        # instance that feeds the most other instances (in a control loop: the
        # simulated process), so data then flows forward along the loop -- process,
        # sensors, estimator, controller, actuators -- and only the edge back into it
        # is one step late.
        # Ties: fewest unresolved inputs, then declaration order (deterministic).
        preds, succs = defaultdict(set), defaultdict(set)
        for link in self.links:
            if link.src != link.dst:
                preds[link.dst].add(link.src)
                succs[link.src].add(link.dst)
        done, order = set(), []
        while len(order) < len(names):
            ready = [n for n in names if n not in done and preds[n] <= done]
            if not ready:
                remaining = [n for n in names if n not in done]
                ready = [min(remaining, key=lambda n: (-len(succs[n] - done), len(preds[n] - done),
                                                       names.index(n)))]
            order.append(ready[0])
            done.add(ready[0])
        return order

    def feedthrough(self, node: str) -> dict:
        """output element name -> set of input element names it depends on directly."""
        fmu = self.nodes[node].instance.fmu
        inputs = {el.name for v in fmu.md.modelVariables if v.causality == "input"
                  for el in fmu.elements(v.name)}
        deps = {}
        for unknown in fmu.md.outputs:
            names = {el.name for el in fmu.elements(unknown.variable.name)}
            if unknown.dependencies is None:
                dep = set(inputs)  # standard: no attribute means "depends on all inputs"
            else:
                dep = {el.name for v in unknown.dependencies if v.causality == "input"
                       for el in fmu.elements(v.name)}
            for n in names:
                deps[n] = dep
        return deps

    def _algebraic_loops(self) -> list[list[str]]:
        graph = defaultdict(set)
        for link in self.links:
            graph[(link.src, link.src_el.name)].add((link.dst, link.dst_el.name))
        for name in self.nodes:
            for out, ins in self.feedthrough(name).items():
                for i in ins:
                    graph[(name, i)].add((name, out))
        loops = [c for c in _strongly_connected(graph) if len(c) > 1]
        if loops and self.scenario.algebraic_loops == "error":
            desc = "; ".join(" -> ".join(f"{i}.{v}" for i, v in loop) for loop in loops)
            raise ConnectionError_(
                f"algebraic loop of direct-feedthrough variables: {desc}",
                file=self.scenario.path,
                hint="break it, or set algebraic_loops = \"iterate\" in [scenario]")
        return [sorted({i for i, _ in loop}) for loop in loops]

    def _check_stop_time(self):
        sc = self.scenario
        span = sc.stop_ticks - sc.start_ticks
        for name, node in self.nodes.items():
            if span % node.instance.step_ticks and not node.instance.fmu.can_vary_step():
                raise ScenarioError(
                    f"stop time is not a multiple of the step ({node.instance.step_ticks} ns) and "
                    "the FMU cannot change its communication step size", file=sc.path,
                    instance=name, hint="choose a stop time that is a multiple of the step")

    # -- buffers ------------------------------------------------------------
    def build_buffers(self, record_all_outputs: bool):
        """Create the batched value blocks and the feeds; call after instantiate."""
        by_dst = defaultdict(list)
        needed_out = defaultdict(dict)
        for link in self.links:
            by_dst[link.dst].append(link)
            needed_out[link.src][_key(link.src_el)] = link.src_el
        for name, node in self.nodes.items():
            spec = node.spec
            if record_all_outputs:
                wanted = node.instance.fmu.outputs()
                if spec.record is not None:
                    keep = set()
                    for ref in spec.record:
                        els = self.fmu_elements(name, ref)
                        if els is None and (name, slotnames.split_element(ref)[0]) in self.unavailable:
                            continue
                        if els is None:
                            raise ScenarioError("record: the variable does not exist",
                                                file=self.scenario.path, instance=name, variable=ref)
                        keep.update(_key(e) for e in els)
                    wanted = [e for e in wanted if _key(e) in keep]
                node.recorded_elements = wanted
                skipped = node.instance.fmu.unrecorded_outputs()
                if skipped:
                    self.warnings.append(f"instance '{name}': outputs {', '.join(skipped)} are not "
                                         "recorded (the recorders carry numbers only)")
                for el in wanted:
                    needed_out[name][_key(el)] = el
            else:
                node.recorded_elements = []
            node.outputs = _blocks(node.instance, list(needed_out[name].values()))
            node.prev = [blk.raw.copy() for blk in node.outputs]
            in_elements = [ln.dst_el for ln in by_dst[name]]
            node.inputs = _blocks(node.instance, in_elements)
        for name, node in self.nodes.items():
            for blk in node.inputs:
                pos = {_key(el): k for k, el in enumerate(blk.elements)}
                groups = defaultdict(list)
                for link in by_dst[name]:
                    key = _key(link.dst_el)
                    if key not in pos:
                        continue
                    src_node = self.nodes[link.src]
                    sblk, sidx = _find(src_node.outputs, link.src_el)
                    groups[(link.src, id(sblk))].append((sblk, sidx, blk.index[pos[key]], link))
                feeds = []
                for (src, _), items in groups.items():
                    sblk = items[0][0]
                    f = np.array([it[3].factor for it in items])
                    o = np.array([it[3].offset for it in items])
                    identity = np.all(f == 1.0) and np.all(o == 0.0)
                    maps = [it[3].mapping for it in items]
                    feeds.append(Feed(self.nodes[src], sblk,
                                      np.array([it[1] for it in items], dtype=np.intp),
                                      np.array([it[2] for it in items], dtype=np.intp),
                                      None if identity else f, None if identity else o,
                                      self.nodes[src].prev[self.nodes[src].outputs.index(sblk)],
                                      _lookup(maps) if any(m is not None for m in maps) else None))
                node.feeds[id(blk)] = feeds
            # recorded under the contract's names (metrics, plots, transforms read those);
            # the FMU's own names go into the channel metadata
            node.recorded = []
            node.channel_metadata = {}
            names = getattr(node, "names", None) or slotnames.NameMap(node.spec.map)
            for el in node.recorded_elements:
                blk, idx = _find(node.outputs, el)
                cname = names.to_contract(el.name)
                if cname != el.name:
                    node.channel_metadata[cname] = el.name
                node.recorded.append((cname, blk, idx))
            node.recorded = _vector_order(node.recorded)
            node.record_scale = self._record_scale(name, node)

    def _record_scale(self, name: str, node) -> dict:
        """Recorded contract element -> (factor, offset) from the FMU's unit to the
        contract's, for a unit that works in other units (deg, kN): the log, the
        metrics and the transforms then read every slot in its contract's units."""
        contract = self.contracts.get(name)
        if contract is None:
            return {}
        out = {}
        fmu = node.instance.fmu
        names = node.names or slotnames.NameMap(node.spec.map)
        for el in node.recorded_elements:
            cname = names.to_contract(el.name)
            base = slotnames.split_element(cname)[0]
            if el.kind != "real" or not contract.has_port(base):
                continue
            want = contract.port(base).unit
            conv = unitdefs.conversion(self.element_unit(name, el), fmu.units, want, {})
            if conv is not None and conv != (1.0, 0.0):
                out[cname] = conv
        return out

    def close(self):
        for node in self.nodes.values():
            node.instance.free()
        for f in self.files.values():
            f.close()


def _key(el):
    """An element's identity in its FMU: FMI 2.0 value references are unique only
    per base type (Real, Integer, Boolean: FMI 2.0 §2.2.7), so the type is part of it."""
    return (el.kind, el.variable.valueReference, el.index)


def _lookup(maps):
    """Per-element value maps as one function on the feed's value vector; values
    without an entry pass unchanged."""
    def apply(v):
        out = v.copy()
        for k, m in enumerate(maps):
            if m is not None:
                out[k] = m.get(v[k].item(), v[k].item())
        return out
    return apply


def _interface(fmu, spec, path) -> str:
    """The interface an instance uses: the scenario's ``interface`` key, else
    co-simulation when the FMU offers it, else model exchange."""
    offered = [i for i, d in (("cs", fmu.md.coSimulation), ("me", fmu.md.modelExchange))
               if d is not None]
    wanted = spec.interface or offered[0]
    if wanted not in offered:
        raise ScenarioError(f"interface = \"{wanted}\", but the FMU offers only "
                            f"{' and '.join(offered)}", file=path, instance=spec.name)
    if wanted == "cs" and spec.integrator is not None:
        raise ScenarioError("integrator applies to model exchange; add interface = \"me\"",
                            file=path, instance=spec.name)
    return wanted


def _vector_order(recorded: list) -> list:
    """Elements of one vector together and in index order (a mapped FMU may declare
    them in any order, or scattered), vectors in order of first appearance."""
    first, keyed = {}, []
    for k, item in enumerate(recorded):
        base, idx = slotnames.split_element(item[0])
        first.setdefault(base, k)
        keyed.append(((first[base], idx or 0, k), item))
    return [item for _, item in sorted(keyed, key=lambda x: x[0])]


def _blocks(instance, elements) -> list[ValueBlock]:
    """Group elements into one ValueBlock per transport kind (per FMI 3.0 type)."""
    groups = defaultdict(list)
    seen = set()
    for el in elements:
        key = _key(el)
        if key in seen:
            continue
        seen.add(key)
        gkey = (kind_of(el.variable.type), el.variable.type if instance.fmu.is_fmi3 else "")
        groups[gkey].append(el)
    return [instance.block(els, kind) for (kind, _), els in groups.items()]


def _find(blocks, el):
    for blk in blocks:
        for k, e in enumerate(blk.elements):
            if _key(e) == _key(el):
                return blk, int(blk.index[k])
    raise KeyError(el.name)


def _strongly_connected(graph) -> list[list]:
    """Tarjan's algorithm (iterative), deterministic order."""
    index, low, on_stack, stack, result = {}, {}, set(), [], []
    counter = [0]
    nodes = sorted(set(graph) | {w for vs in graph.values() for w in vs})
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(sorted(graph.get(root, ()))))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            advanced = False
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph.get(w, ())))))
                    advanced = True
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                result.append(sorted(comp))
    return result


def _suggest(name: str, fmu: FmuFile) -> str:
    import difflib
    bases = sorted({n.split("[")[0] for n in fmu.variables})
    close = difflib.get_close_matches(name.split("[")[0], bases, n=3)
    return f"did you mean {', '.join(close)}?" if close else "see the FMU's variables with `proxops info`"
