"""Builds the runner's test FMUs with pythonfmu into an output directory.

usage: python build_fmus.py OUT_DIR

Writes Plant.fmu, Controller.fmu and Faulty.fmu as pythonfmu builds them (their outputs
declare no dependencies, which FMI 2.0 reads as "depends on every input"), plus
PlantDeclared.fmu and ControllerDeclared.fmu with ModelStructure/Outputs dependencies
filled in (plant outputs: none; controller u: x), and broken variants of the plant for
the error tests: NoModelDescription.fmu (a ZIP without modelDescription.xml),
ModelExchangeOnly.fmu (no CoSimulation element), Fmi3.fmu (fmiVersion 3.0), Fmi1.fmu
(fmiVersion 1.0) and NoBinary.fmu (no binaries/ directory). FMUs newer than their sources
are not rebuilt.
"""

import pathlib
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile

HERE = pathlib.Path(__file__).resolve().parent
PYTHONFMU = pathlib.Path(sys.executable).parent / "pythonfmu"

# Output name -> names of the inputs it depends on directly.
DECLARED = {
    "Plant": {"x": [], "steps": []},
    "Controller": {"u": ["x"]},
}


def up_to_date(target, sources):
    return target.exists() and all(target.stat().st_mtime >= s.stat().st_mtime for s in sources)


def build(name, out):
    script = HERE / f"{name}.py"
    fmu = out / f"{name}.fmu"
    if up_to_date(fmu, [script]):
        return fmu
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([str(PYTHONFMU), "build", "-f", str(script), "-d", tmp], check=True,
                       stdout=subprocess.DEVNULL)
        pathlib.Path(tmp, f"{name}.fmu").replace(fmu)
    return fmu


def variant(fmu, target, edit, drop=None):
    """Copies `fmu` to `target`, with `edit(root)` applied to its model description and
    the entries starting with `drop` left out."""
    if up_to_date(target, [fmu, pathlib.Path(__file__)]):
        return
    with zipfile.ZipFile(fmu) as src:
        root = ET.fromstring(src.read("modelDescription.xml"))
        edit(root)
        xml = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
        partial = target.with_suffix(".part")
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as dst:
            for item in src.infolist():
                if drop and item.filename.startswith(drop):
                    continue
                data = xml if item.filename == "modelDescription.xml" else src.read(item)
                dst.writestr(item, data)
        partial.replace(target)


def declare(deps):
    def edit(root):
        variables = root.find("ModelVariables").findall("ScalarVariable")
        index = {v.get("name"): i + 1 for i, v in enumerate(variables)}
        for unknown in root.find("ModelStructure").find("Outputs").findall("Unknown"):
            name = variables[int(unknown.get("index")) - 1].get("name")
            unknown.set("dependencies", " ".join(str(index[d]) for d in deps[name]))

    return edit


def model_exchange_only(root):
    cs = root.find("CoSimulation")
    cs.tag = "ModelExchange"
    for attr in ["canHandleVariableCommunicationStepSize", "canInterpolateInputs"]:
        cs.attrib.pop(attr, None)


def version(v):
    def edit(root):
        root.set("fmiVersion", v)

    return edit


def main():
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    for name in ["Plant", "Controller", "Faulty"]:
        fmu = build(name, out)
        if name in DECLARED:
            variant(fmu, out / f"{name}Declared.fmu", declare(DECLARED[name]))
    plant = out / "Plant.fmu"
    variant(plant, out / "ModelExchangeOnly.fmu", model_exchange_only)
    variant(plant, out / "Fmi3.fmu", version("3.0"))
    variant(plant, out / "Fmi1.fmu", version("1.0"))
    variant(plant, out / "NoBinary.fmu", lambda root: None, drop="binaries/")
    empty = out / "NoModelDescription.fmu"
    if not empty.exists():
        with zipfile.ZipFile(empty, "w") as z:
            z.writestr("resources/readme.txt", "no model description here")


if __name__ == "__main__":
    main()
