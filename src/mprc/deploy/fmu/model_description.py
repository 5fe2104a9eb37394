"""modelDescription.xml of an mprc FMU, FMI 2.0 or FMI 3.0 co-simulation, and FMI 3's buildDescription.xml."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

from mprc.deploy.fmu.variables import BASE_UNITS, Variable, exponents

__all__ = ["Description", "model_description", "build_description"]


@dataclass(frozen=True)
class Description:
    """What the XML says about the FMU besides its variables.

    Attributes
    ----------
    model_identifier : str - the binary's name, a C identifier
    token : str - the instantiation token (FMI 3) / GUID (FMI 2)
    description : str - the unit, its design verdict and envelope
    version : str - mprc's version (generationTool)
    step_s : float - the current period: the FMU advances in whole ones
    default_step_s : float - the communication step the FMU suggests (DefaultExperiment)
    sources : list of str - the C files to compile, relative to sources/
    clocks : list of (name, interval [s], meaning) - FMI 3 periodic input clocks
    """

    model_identifier: str
    token: str
    description: str
    version: str
    step_s: float
    default_step_s: float
    sources: list[str]
    clocks: list[tuple[str, float, str]]


def _num(x: float) -> str:
    return repr(float(x))


def _units(variables: list[Variable]) -> ET.Element:
    defs = ET.Element("UnitDefinitions")
    for unit in sorted({v.unit for v in variables if v.unit} | {"s"}):
        u = ET.SubElement(defs, "Unit", name=unit)
        ET.SubElement(u, "BaseUnit", {b: str(e) for b, e in zip(BASE_UNITS, exponents(unit)) if e})
    return defs


def _attributes(v: Variable, fmi: int) -> dict[str, str]:
    a = {"name": v.name, "causality": v.causality, "variability": v.variability, "description": v.description}
    if v.causality == "parameter" or v.causality == "input":
        if fmi == 3:
            a["start"] = _num(v.start)
        if v.causality == "parameter":
            a["initial"] = "exact"
    else:
        a["initial"] = "calculated"
    return a


def _real_attributes(v: Variable) -> dict[str, str]:
    a = {}
    if v.unit:
        a["unit"] = v.unit
    if v.min is not None:
        a["min"] = _num(v.min)
    if v.max is not None:
        a["max"] = _num(v.max)
    return a


def model_description(variables: list[Variable], d: Description, fmi: int) -> bytes:
    """The modelDescription.xml of an FMU with ``variables`` (value reference = index), FMI ``fmi`` (2 or 3)."""
    common = {
        "modelName": d.model_identifier,
        "description": d.description,
        "generationTool": f"mprc {d.version}",
        "variableNamingConvention": "structured",
    }
    if fmi == 2:
        root = ET.Element(
            "fmiModelDescription", fmiVersion="2.0", guid=d.token, numberOfEventIndicators="0", **common
        )
        cs = ET.SubElement(
            root,
            "CoSimulation",
            modelIdentifier=d.model_identifier,
            canHandleVariableCommunicationStepSize="true",
            canNotUseMemoryManagementFunctions="true",
        )
        files = ET.SubElement(cs, "SourceFiles")
        for name in d.sources:
            ET.SubElement(files, "File", name=name)
    else:
        root = ET.Element("fmiModelDescription", fmiVersion="3.0", instantiationToken=d.token, **common)
        ET.SubElement(
            root,
            "CoSimulation",
            modelIdentifier=d.model_identifier,
            canHandleVariableCommunicationStepSize="true",
            fixedInternalStepSize=_num(d.step_s),
            hasEventMode="true" if d.clocks else "false",
        )
    root.append(_units(variables))
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="1.0", stepSize=_num(d.default_step_s))
    mv = ET.SubElement(root, "ModelVariables")
    if fmi == 3:  # after the variables and the two clock references (MPRC_FMU_VR_TIME)
        ET.SubElement(
            mv,
            "Float64",
            name="time",
            valueReference=str(len(variables) + 2),
            causality="independent",
            variability="continuous",
            description="simulation time",
            unit="s",
        )
    for vr, v in enumerate(variables):
        if fmi == 2:
            sv = ET.SubElement(mv, "ScalarVariable", valueReference=str(vr), **_attributes(v, 2))
            real = _real_attributes(v)
            if v.causality in ("parameter", "input"):
                real["start"] = _num(v.start)
            ET.SubElement(sv, "Real", real)
        else:
            ET.SubElement(mv, "Float64", valueReference=str(vr), **_attributes(v, 3), **_real_attributes(v))
    if fmi == 3:
        for i, (name, interval, meaning) in enumerate(d.clocks):
            ET.SubElement(
                mv,
                "Clock",
                name=name,
                valueReference=str(len(variables) + i),
                causality="input",
                variability="discrete",
                intervalVariability="constant",
                intervalDecimal=_num(interval),
                description=meaning,
            )
    ms = ET.SubElement(root, "ModelStructure")
    outputs = [vr for vr, v in enumerate(variables) if v.causality == "output"]
    if fmi == 2:
        out = ET.SubElement(ms, "Outputs")
        for vr in outputs:
            ET.SubElement(out, "Unknown", index=str(vr + 1))
        init = ET.SubElement(ms, "InitialUnknowns")
        for vr in outputs:
            ET.SubElement(init, "Unknown", index=str(vr + 1))
    else:
        for vr in outputs:
            ET.SubElement(ms, "Output", valueReference=str(vr))
        for vr in outputs:
            ET.SubElement(ms, "InitialUnknown", valueReference=str(vr))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def build_description(d: Description, defines: dict[str, str]) -> bytes:
    """FMI 3's sources/buildDescription.xml: the C files, the include folder and the definitions."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    conf = ET.SubElement(root, "BuildConfiguration", modelIdentifier=d.model_identifier)
    files = ET.SubElement(
        conf, "SourceFileSet", language="C99"
    )  # the schema's order: files, definitions, folders
    for name in d.sources:
        ET.SubElement(files, "SourceFile", name=name)
    for name, value in defines.items():
        ET.SubElement(files, "PreprocessorDefinition", name=name, **({"value": value} if value else {}))
    ET.SubElement(files, "IncludeDirectory", name=".")
    ET.SubElement(conf, "Library", name="m")
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"
