"""The catalogue of conformance rules: id, default severity, what it checks, the fix.

Every finding the checker emits names one of these ids, so a user can look the
rule up in RULES.md (a test keeps that file and this table in step) and a CI job
can allow or forbid a rule by id.
"""
from __future__ import annotations

from dataclasses import dataclass

ERROR, WARNING, INFO = "error", "warning", "info"
SEVERITIES = (ERROR, WARNING, INFO)


@dataclass(frozen=True)
class Rule:
    id: str
    severity: str
    title: str
    hint: str


def _rules(*rows: tuple[str, str, str, str]) -> dict[str, Rule]:
    table = {}
    for rule_id, severity, title, hint in rows:
        assert rule_id not in table, rule_id
        assert severity in SEVERITIES, rule_id
        table[rule_id] = Rule(rule_id, severity, title, hint)
    return table


RULES: dict[str, Rule] = _rules(
    # --- archive (no code runs; also enforced by safe_archive.open_fmu) ---------
    ("ARCH-NOT-FOUND", ERROR, "the FMU file exists",
     "check the path"),
    ("ARCH-ZIP", ERROR, "the FMU is a readable ZIP archive with intact CRCs",
     "re-export the FMU; an FMU is a ZIP file with modelDescription.xml at its root"),
    ("ARCH-PATH", ERROR, "no absolute, '..', drive-letter or NUL member paths (zip-slip)",
     "re-pack the archive with relative paths below its root"),
    ("ARCH-BACKSLASH", WARNING, "member paths use '/' as separator, not '\\'",
     "re-pack the archive with forward slashes (ZIP APPNOTE 4.4.17)"),
    ("ARCH-SYMLINK", ERROR, "no symbolic links or special files in the archive",
     "replace the link by the file it points to"),
    ("ARCH-DUPLICATE", ERROR, "every member path occurs once",
     "re-pack the archive without duplicate entries"),
    ("ARCH-COMPRESSION", ERROR, "members are stored or deflated (FMI: 'deflate' or 'store')",
     "re-pack with ZIP_DEFLATED or ZIP_STORED"),
    ("ARCH-ENCRYPTED", ERROR, "no encrypted members",
     "re-pack the archive without encryption"),
    ("ARCH-SIZE", ERROR, "declared sizes, member count and compression ratio within limits (zip bomb)",
     "shrink the archive, or raise the limits if the FMU is trusted and really this large"),
    ("ARCH-MD-MISSING", ERROR, "modelDescription.xml is at the archive root",
     "put modelDescription.xml at the root, not in a sub-folder"),
    ("ARCH-BINARY-MISSING", ERROR, "a binary for this platform at binaries/<platform>/<modelIdentifier><ext>",
     "build the FMU for this platform (or compile its sources/ with fmpy.util.compile_platform_binary)"),
    ("ARCH-PLATFORM", ERROR, "the FMU has binaries for this platform, not only for others",
     "export the FMU for this platform"),
    ("ARCH-LAYOUT", WARNING, "top-level entries are the standard ones (binaries, sources, resources, documentation, ...)",
     "move custom files into resources/ or extra/"),
    # --- modelDescription: XML and schema ---------------------------------------
    ("MD-XML", ERROR, "modelDescription.xml is well-formed XML within size limits",
     "fix the XML syntax"),
    ("MD-XML-ENTITY", ERROR, "no DTD entity declarations or external DTDs (entity expansion, XXE)",
     "remove the DOCTYPE; FMI model descriptions need none"),
    ("MD-VERSION", ERROR, "fmiVersion is 2.0 or 3.x",
     "set fmiVersion to \"2.0\" or \"3.0\""),
    ("MD-XSD", ERROR, "modelDescription.xml validates against the FMI XSD of its version",
     "fix the element or attribute named in the message"),
    ("MD-MODEL-IDENTIFIER", ERROR, "modelIdentifier is a C identifier (it names the binary)",
     "use letters, digits and '_' only, starting with a letter or '_'"),
    # --- modelDescription: static semantics --------------------------------------
    ("MD-NAME-UNIQUE", ERROR, "variable names are unique",
     "rename one of the variables"),
    # a warning, not an error: the variable stays usable by name, only its array reading is lost;
    # real exporters (CasADi's '__assign__der(x)__') get this wrong and must stay usable (docs/conformance.md)
    ("MD-NAME-STRUCTURED", WARNING, "names follow the structured naming grammar when declared 'structured'",
     "write vector elements as name[1], name[2]; quote other names as 'name'"),
    ("MD-NAME-FLAT", ERROR, "flat names contain no CR, LF or TAB",
     "remove control characters from the name"),
    ("MD-VR-UNIQUE", ERROR, "value references are unique (FMI 3.0; FMI 2.0: per type, except aliases)",
     "give each variable its own valueReference"),
    ("MD-ALIAS", ERROR, "FMI 2.0 alias sets are consistent (same variability, at most one start value)",
     "give aliases the same variability and keep the start value on one of them only"),
    ("MD-CAUSALITY", ERROR, "the causality/variability/initial combination is legal",
     "see the FMI tables of legal combinations; e.g. an input has no 'initial', a parameter is fixed or tunable"),
    ("MD-VARIABILITY-TYPE", ERROR, "only Real/Float variables are continuous",
     "declare variability=\"discrete\" (or fixed/tunable) on Integer, Boolean, String and Enumeration variables"),
    ("MD-START-REQUIRED", ERROR, "a start value where required (inputs, initial exact/approx)",
     "add a start attribute"),
    ("MD-START-FORBIDDEN", ERROR, "no start value where forbidden (initial calculated, independent)",
     "remove the start attribute or change 'initial'"),
    ("MD-START-RANGE", WARNING, "start values lie within [min, max]",
     "fix the start value or the range"),
    ("MD-TYPE-REF", ERROR, "declaredType names a TypeDefinition of the same base type",
     "define the type in TypeDefinitions or fix the reference"),
    ("MD-ENUM", ERROR, "Enumeration start values are items of the declared type",
     "use one of the type's item values"),
    ("MD-UNIT-UNDEFINED", ERROR, "every unit and displayUnit used is defined in UnitDefinitions",
     "add a <Unit name=...> with its <BaseUnit> to UnitDefinitions"),
    ("MD-UNIT-DUPLICATE", ERROR, "unit names in UnitDefinitions are unique",
     "remove the duplicate Unit"),
    ("MD-UNIT-CONSISTENT", WARNING, "a unit's BaseUnit matches what its name says (e.g. 'mm': m, factor 0.001)",
     "fix the BaseUnit exponents/factor, or the unit's name"),
    ("MD-DIMENSION", ERROR, "FMI 3.0 array dimensions have a start or name an integer structural parameter",
     "give <Dimension start=\"n\"/> or point valueReference at a structuralParameter of an integer type"),
    ("MD-UNIT-MISSING", WARNING, "Real inputs, outputs and parameters declare a unit (project convention, README.md Conventions)",
     "add unit=\"...\" (\"1\" for dimensionless) so connections can be checked"),
    ("MD-UNIT-BASE", INFO, "units declare their SI BaseUnit, so dimensions can be checked",
     "add <BaseUnit .../> with the SI exponents"),
    ("MD-MS-OUTPUTS", ERROR, "ModelStructure/Outputs lists exactly the outputs, in order",
     "list one <Unknown> per output variable, ordered by index"),
    ("MD-MS-INITIAL-UNKNOWNS", ERROR, "ModelStructure/InitialUnknowns lists exactly the required unknowns",
     "list every output with initial approx/calculated, every calculatedParameter, and states/derivatives "
     "with initial approx/calculated (pythonfmu 0.7 writes none: post-process the modelDescription)"),
    ("MD-MS-DERIVATIVES", ERROR, "ModelStructure/Derivatives references variables that have a 'derivative' attribute",
     "point each Derivative at the variable that declares derivative=..."),
    ("MD-MS-REF", ERROR, "ModelStructure indices, value references and dependencies point at existing variables",
     "fix the index/valueReference; FMI 2.0 indices are 1-based positions in ModelVariables"),
    ("MD-MS-DEPENDENCY", WARNING, "ModelStructure dependencies name only knowns (inputs, states, time; "
     "at initialisation also exact start values)",
     "list the inputs/states the unknown depends on; the master derives direct feedthrough (algebraic loops) from it"),
    ("MD-DERIVATIVE-REF", ERROR, "a 'derivative' attribute names an existing Real state",
     "fix the derivative index/valueReference"),
    ("MD-INDEPENDENT", ERROR, "at most one independent variable (FMI 3.0: exactly one)",
     "declare exactly one time variable with causality=\"independent\""),
    ("MD-DEFAULT-EXPERIMENT", WARNING, "DefaultExperiment is sane (start < stop, stepSize > 0, tolerance > 0)",
     "fix startTime/stopTime/stepSize/tolerance"),
    ("MD-CAPABILITY", INFO, "capability flags that limit what can be checked or how the FMU can be used",
     "nothing to fix; the message tells which checks were skipped"),
    # --- dynamic (the FMU runs, in a child process) ------------------------------
    ("DYN-LOAD", ERROR, "the binary loads and exports the FMI functions",
     "link the binary against nothing the machine that runs it lacks; export the FMI symbols"),
    ("DYN-INSTANTIATE", ERROR, "instantiate returns an instance",
     "check the FMU's log; the GUID/instantiationToken must match modelDescription.xml"),
    ("DYN-TWO-INSTANCES", ERROR, "two instances live at once and step independently and identically",
     "keep all state in the instance, none in globals; pythonfmu: a unique slave script name"),
    ("DYN-INIT", ERROR, "setup/enter/exit initialisation mode succeed",
     "see the FMU's log messages"),
    ("DYN-START-VALUES", WARNING, "inputs and parameters hold their declared start values in initialisation mode",
     "make the FMU's built-in defaults equal the modelDescription's start values"),
    ("DYN-STEP", ERROR, "doStep succeeds with constant, varying and very small communication steps",
     "see the FMU's log messages; an FMU that only takes fixed steps must declare "
     "canHandleVariableCommunicationStepSize=\"false\""),
    ("DYN-STEP-LARGE", WARNING, "a large communication step is taken or refused cleanly",
     "return Discard (not Error) if the step is too large, or sub-step internally"),
    ("DYN-OUTPUT-FINITE", ERROR, "outputs are finite (no NaN/Inf) at start values",
     "guard divisions and initialise all states"),
    ("DYN-DETERMINISTIC", ERROR, "the same calls give the same outputs, bit for bit",
     "seed every random generator from a parameter; keep no state between instances"),
    ("DYN-RESET", ERROR, "after reset and re-initialisation the FMU repeats its first run bit for bit",
     "reset every state, including counters and random generators, in reset()"),
    ("DYN-STATE-ROUNDTRIP", ERROR, "get/set FMU state: redoing a step from a saved state reproduces it bit for bit",
     "save the complete internal state (incl. random generators) in getFMUState"),
    ("DYN-STATE-SERIALIZE", ERROR, "serialise/deserialise FMU state round-trips bit for bit",
     "serialise the complete state; size and bytes must match what deserialise expects"),
    ("DYN-TERMINATE", ERROR, "terminate and free succeed",
     "see the FMU's log messages"),
    ("DYN-ILLEGAL-CALL", WARNING, "calls the standard forbids (doStep before initialisation, step size <= 0) are refused",
     "return Error for calls in the wrong state or with h <= 0 instead of accepting them"),
    ("DYN-FMU-ERROR", ERROR, "the FMU returned Error/Fatal (with its log messages)",
     "see the FMU's log messages quoted in the finding"),
    ("DYN-CRASH", ERROR, "the FMU does not crash the process (signal, abort, exit)",
     "debug the FMU at the call named in the finding; the checker survived it in a child process"),
    ("DYN-TIMEOUT", ERROR, "each dynamic phase ends within the time limit",
     "look for an endless loop at the call named in the finding, or raise --timeout"),
    ("MASTER-UNSUPPORTED", WARNING, "the FMU uses a part of the standard this master does not run "
     "(FMI 3.0 Scheduled Execution, clocks)",
     "nothing is wrong with the FMU; run it with a master that supports it, or export it for "
     "co-simulation or model exchange without clocks"),
    ("DYN-ME", INFO, "model-exchange interface: the checker initialises it and evaluates derivatives",
     "nothing to fix"),
    # --- slot contract -----------------------------------------------------------
    ("SLOT-CONTRACT", ERROR, "the slot contract and the mapping file can be read",
     "check the slot name / contract.toml path and the mapping file syntax"),
    ("SLOT-MISSING-VAR", ERROR, "every required contract port has a variable (directly or through the mapping)",
     "add the variable, or map the contract port to the FMU's name in a mapping file"),
    ("SLOT-OPTIONAL-VAR", WARNING, "optional contract ports are provided",
     "add the variable if the unit can provide it"),
    ("SLOT-CAUSALITY", ERROR, "the FMU variable has the contract's causality",
     "an input must be causality=\"input\", an output \"output\", a parameter \"parameter\""),
    ("SLOT-TYPE", ERROR, "the FMU variable's type is compatible with the contract's",
     "Real <-> Real/Float64 (Float32 with a warning), Integer <-> Integer/IntXX, Boolean <-> Boolean"),
    ("SLOT-UNIT", ERROR, "the FMU variable's unit has the contract unit's dimension",
     "declare the SI unit of the contract, or one of the same dimension"),
    ("SLOT-UNIT-SCALE", WARNING, "the unit has the right dimension but a different scale/offset (converted by the master)",
     "use the contract's SI unit to avoid conversions"),
    ("SLOT-SIZE", ERROR, "vector ports have all elements [1..n] (or an FMI 3.0 array of length n)",
     "declare name[1]..name[n] (or a 1-D array of length n)"),
    ("SLOT-BEHAVIOUR", ERROR, "the slot's behavioural check passes",
     "see the message: it states the measured and the required figure"),
    ("SLOT-BEHAVIOUR-NONE", INFO, "whether a behavioural check exists for the slot",
     "nothing to fix; behavioural checks are registered per slot in proxops.master.conformance.behaviour"),
    ("SLOT-SCENARIO", ERROR, "wired into the scenario (--scenario), every connection and consumer of the slot resolves and every unit converts",
     "map the names the message gives (--map), or give the FMU the port; units must have the contract's dimension"),
    ("SLOT-SCENARIO-RUN", ERROR, "wired into the scenario, the FMU starts and runs its first seconds",
     "see the message: the run's own error, as `proxops run SC --replace` would print it"),
)


def rule(rule_id: str) -> Rule:
    try:
        return RULES[rule_id]
    except KeyError:
        raise KeyError(f"unknown conformance rule id {rule_id!r}") from None
