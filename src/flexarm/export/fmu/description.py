"""The FMU's XML: ``modelDescription.xml`` (FMI 2.0 or 3.0) and, for FMI 3, ``sources/buildDescription.xml``."""

from __future__ import annotations

import time
from xml.sax.saxutils import quoteattr

from .model import UNITS, FmuModel


def _unit(unit: str) -> str | None:
    return UNITS[unit][0] if unit in UNITS else None


def _units_block(fm: FmuModel, extra=()) -> list:
    used = sorted({_unit(v.unit) for v in fm.variables if _unit(v.unit)} | set(extra))
    by_name = {name: base for name, base in UNITS.values()}
    lines = ["  <UnitDefinitions>"]
    for name in used:
        base = " ".join(f'{k}="{e}"' for k, e in sorted(by_name[name].items()))
        lines.append(f"    <Unit name={quoteattr(name)}><BaseUnit {base}/></Unit>")
    lines.append("  </UnitDefinitions>")
    return lines


def _attributes(**kw) -> str:
    return " ".join(f"{k}={quoteattr(str(v))}" for k, v in kw.items() if v is not None)


def _number(v: float) -> str:
    return repr(float(v))


def model_description(fm: FmuModel, fmi_version: int, kinds: tuple, identifier: str, guid: str, sources: list,
                      tool: str) -> str:
    """modelDescription.xml of ``fm`` for FMI ``fmi_version`` (2 or 3) with the interfaces ``kinds``."""
    stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    what = f"flexarm: {fm.description or fm.name}" + (f" (its {fm.controller['name']} controller bundled)" if fm.with_controller else "")
    head = dict(modelName=f"flexarm {fm.name}", description=what, generationTool=tool,
                generationDateAndTime=stamp, variableNamingConvention="structured")
    if fmi_version == 2:
        head = {"fmiVersion": "2.0", **head, "guid": guid, "numberOfEventIndicators": str(len(fm.events))}
    else:
        head = {"fmiVersion": "3.0", **head, "instantiationToken": guid}
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', f"<fmiModelDescription {_attributes(**head)}>"]
    files = "".join(f'<File name="{name}"/>' for name in sources)
    if "me" in kinds:
        if fmi_version == 2:
            lines.append(f'  <ModelExchange modelIdentifier="{identifier}" canGetAndSetFMUstate="false" '
                         f'canSerializeFMUstate="false" providesDirectionalDerivative="false">'
                         f"<SourceFiles>{files}</SourceFiles></ModelExchange>")
        else:
            lines.append(f'  <ModelExchange modelIdentifier="{identifier}" canGetAndSetFMUState="false" '
                         f'canSerializeFMUState="false" providesDirectionalDerivatives="false" '
                         f'needsCompletedIntegratorStep="false"/>')
    if "cs" in kinds:
        if fmi_version == 2:
            lines.append(f'  <CoSimulation modelIdentifier="{identifier}" canHandleVariableCommunicationStepSize="true" '
                         f'canInterpolateInputs="true" maxOutputDerivativeOrder="0" canGetAndSetFMUstate="false" '
                         f'canSerializeFMUstate="false" providesDirectionalDerivative="false">'
                         f"<SourceFiles>{files}</SourceFiles></CoSimulation>")
        else:
            lines.append(f'  <CoSimulation modelIdentifier="{identifier}" canHandleVariableCommunicationStepSize="true" '
                         f'canGetAndSetFMUState="false" canSerializeFMUState="false" '
                         f'providesDirectionalDerivatives="false" hasEventMode="false" '
                         # fmi3DoStep returns early where r reaches solver.r_min, when the importer allows it
                         f'mightReturnEarlyFromDoStep="true"/>')
    lines += _units_block(fm, extra=("s",) if fmi_version == 3 else ())
    s = fm.solver
    lines.append(f'  <DefaultExperiment startTime="0.0" stopTime="{_number(s["t_end"])}" '
                 f'tolerance="{_number(fm.parameters[[p[0] for p in fm.parameters].index("solver.rtol")][3])}" '
                 f'stepSize="{_number(s["output_step"])}"/>')
    lines.append("  <ModelVariables>")
    by_name = {v.name: v for v in fm.variables}
    index = {v.name: k + 1 for k, v in enumerate(fm.variables)}  # FMI 2: 1-based ModelVariables index
    if fmi_version == 3:
        lines.append(f'    <Float64 name="time" valueReference="{len(fm.variables)}" causality="independent" '
                     f'variability="continuous" description="time" unit="s"/>')
    for v in fm.variables:
        attrs = dict(name=v.name, valueReference=v.vr, description=v.description or None, causality=v.causality,
                     variability=v.variability, initial=_initial(v))
        real = dict(unit=_unit(v.unit), start=None if v.start is None else _number(v.start),
                    nominal=None if v.nominal is None else _number(v.nominal))
        if v.derivative_of is not None:
            real["derivative"] = index[v.derivative_of] if fmi_version == 2 else by_name[v.derivative_of].vr
        if fmi_version == 2:
            real = {k: real[k] for k in ("unit", "nominal", "derivative", "start") if k in real and real[k] is not None}
            lines.append(f"    <ScalarVariable {_attributes(**attrs)}><Real {_attributes(**real)}/></ScalarVariable>")
        else:
            lines.append(f"    <Float64 {_attributes(**attrs, **real)}/>")
    lines.append("  </ModelVariables>")
    outputs = [v for v in fm.variables if v.causality == "output"]
    derivatives = [v for v in fm.variables if v.kind == "derivative"] if "me" in kinds else []
    initial = [v for v in fm.variables if (v.causality == "output" and _initial(v) != "exact")]
    initial = sorted(initial + derivatives, key=lambda v: v.vr)
    lines.append("  <ModelStructure>")
    if fmi_version == 2:
        for tag, group in (("Outputs", outputs), ("Derivatives", derivatives), ("InitialUnknowns", initial)):
            if group:
                lines.append(f"    <{tag}>" + "".join(f'<Unknown index="{index[v.name]}"/>' for v in group)
                             + f"</{tag}>")
    else:
        lines += [f'    <Output valueReference="{v.vr}"/>' for v in outputs]
        lines += [f'    <ContinuousStateDerivative valueReference="{v.vr}"/>' for v in derivatives]
        lines += [f'    <InitialUnknown valueReference="{v.vr}"/>' for v in initial]
        if "me" in kinds:
            lines += [f'    <EventIndicator valueReference="{v.vr}"/>' for v in fm.variables if v.kind == "event"]
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


def _initial(v) -> str | None:
    if v.causality == "parameter":
        return "exact"
    if v.kind == "state":
        return "exact"
    if v.causality == "output":
        return "calculated"
    return None


def build_description(identifier: str, sources: list) -> str:
    """sources/buildDescription.xml (FMI 3): how to compile the binary from the sources."""
    files = "\n".join(f'      <SourceFile name="{name}"/>' for name in sources)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<fmiBuildDescription fmiVersion="3.0">\n'
            f'  <BuildConfiguration modelIdentifier="{identifier}" description="any C99 compiler; link libm">\n'
            f'    <SourceFileSet language="C99">\n{files}\n    </SourceFileSet>\n'
            '    <Library name="m" description="the C math library (on Linux and macOS)"/>\n'
            "  </BuildConfiguration>\n</fmiBuildDescription>\n")
