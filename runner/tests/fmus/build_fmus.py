"""Builds the runner's test FMUs with pythonfmu into an output directory.

usage: python build_fmus.py OUT_DIR

Writes Plant.fmu, Controller.fmu and Faulty.fmu as pythonfmu builds them (their outputs
declare no dependencies, which FMI 2.0 reads as "depends on every input"), plus
PlantDeclared.fmu and ControllerDeclared.fmu with ModelStructure/Outputs dependencies
filled in (plant outputs: none; controller u: x), and NoModelDescription.fmu, a ZIP
without modelDescription.xml. FMUs newer than their sources are not rebuilt.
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


def declare(fmu, deps, target):
    if up_to_date(target, [fmu, pathlib.Path(__file__)]):
        return
    with zipfile.ZipFile(fmu) as src:
        root = ET.fromstring(src.read("modelDescription.xml"))
        variables = root.find("ModelVariables").findall("ScalarVariable")
        index = {v.get("name"): i + 1 for i, v in enumerate(variables)}
        for unknown in root.find("ModelStructure").find("Outputs").findall("Unknown"):
            name = variables[int(unknown.get("index")) - 1].get("name")
            unknown.set("dependencies", " ".join(str(index[d]) for d in deps[name]))
        xml = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
        partial = target.with_suffix(".part")
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as dst:
            for item in src.infolist():
                data = xml if item.filename == "modelDescription.xml" else src.read(item)
                dst.writestr(item, data)
        partial.replace(target)


def main():
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    for name in ["Plant", "Controller", "Faulty"]:
        fmu = build(name, out)
        if name in DECLARED:
            declare(fmu, DECLARED[name], out / f"{name}Declared.fmu")
    empty = out / "NoModelDescription.fmu"
    if not empty.exists():
        with zipfile.ZipFile(empty, "w") as z:
            z.writestr("resources/readme.txt", "no model description here")


if __name__ == "__main__":
    main()
