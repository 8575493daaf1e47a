"""ShutterPointing.ssp as a unit of a larger system (issue 14).

The archive's default SystemStructure.ssd is the flat system libcosim loads; its variant
Subsystem.ssd gives the system connectors of its own (omega in; line of sight, jitter and PSF figures
out), each connected inside, with SSP units. A second SSD includes the archive as one component
(`application/x-ssp-package`, `resources/ShutterPointing.ssp#Subsystem.ssd`, SSP 1.0 §5.3.3).

No importer here runs a component that is itself an SSP: libcosim refuses system connectors, and
fmpy runs nested systems only when they are written inline. So the outer system is run the way SSP
defines the inclusion, by the `inline` below: the component is replaced by the system of the SSD it
names, under the component's name, with that system's resources moved along. fmpy then runs it, and
it must give what the subsystem gives on its own and follow the outer system's omega.
"""

import copy
import io
import subprocess
import zipfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import Parameter, ParameterSet

from conftest import _run
from test_chain import SCHEMA

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
for prefix, uri in NS.items():
    ET.register_namespace(prefix, uri)
SSD = "{%s}" % NS["ssd"]
OUTPUTS = ["los.x", "los.y", "jitter.rms_x", "jitter.rms_y", "psf.ree80", "psf.ellipticity"]
STEP, STOP = 5e-4, 0.4


@pytest.fixture(scope="module")
def ssp(cli, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("nesting")
    _run([cli, "package", "--chain", "--out", out], "shutter-fmu package --chain")
    return out / "ShutterPointing.ssp"


def with_default(ssp_path: Path, ssd_name: str, out: Path) -> Path:
    """A copy of the archive whose default SSD is `ssd_name` (fmpy reads only the default)."""
    with zipfile.ZipFile(ssp_path) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.namelist():
            if item.endswith(".ssd") and "/" not in item:
                continue
            dst.writestr(item, src.read(item))
        dst.writestr("SystemStructure.ssd", src.read(ssd_name))
    return out


def outer_ssd(subsystem_ssd: bytes) -> bytes:
    """A system `Telescope` whose one component is the ShutterPointing archive, with the subsystem's
    connectors, its omega driven by the outer system's and its outputs brought out."""
    inner = ET.fromstring(subsystem_ssd).find("ssd:System", NS)
    root = ET.Element(SSD + "SystemStructureDescription", {"version": "1.0", "name": "Telescope"})
    system = ET.SubElement(root, SSD + "System", {"name": "Telescope"})
    connectors = ET.SubElement(system, SSD + "Connectors")
    elements = ET.SubElement(system, SSD + "Elements")
    component = ET.SubElement(elements, SSD + "Component", {
        "name": "unit", "type": "application/x-ssp-package", "source": "resources/ShutterPointing.ssp#Subsystem.ssd"})
    component.append(copy.deepcopy(inner.find("ssd:Connectors", NS)))
    connections = ET.SubElement(system, SSD + "Connections")
    for c in inner.findall("ssd:Connectors/ssd:Connector", NS):
        connectors.append(copy.deepcopy(c))
        name = c.get("name")
        if c.get("kind") == "input":
            ET.SubElement(connections, SSD + "Connection", {"startConnector": name, "endElement": "unit", "endConnector": name})
        else:
            ET.SubElement(connections, SSD + "Connection", {"startElement": "unit", "startConnector": name, "endConnector": name})
    root.append(copy.deepcopy(ET.fromstring(subsystem_ssd).find("ssd:Units", NS)))
    ET.SubElement(root, SSD + "DefaultExperiment", {"startTime": "0", "stopTime": str(STOP)})
    return ET.tostring(root, xml_declaration=True, encoding="UTF-8")


def inline(outer_ssp: Path, out: Path) -> Path:
    """The outer archive with every `application/x-ssp-package` component replaced by the system of
    the SSD its source names, under the component's name; that archive's resources move to
    resources/<component>/ and its sources and parameter bindings follow them."""
    with zipfile.ZipFile(outer_ssp) as outer:
        root = ET.fromstring(outer.read("SystemStructure.ssd"))
        files = {n: outer.read(n) for n in outer.namelist() if n != "SystemStructure.ssd"}
    for parent in root.iter(SSD + "Elements"):
        for component in list(parent):
            if component.get("type") != "application/x-ssp-package":
                continue
            path, _, variant = component.get("source").partition("#")
            name = component.get("name")
            with zipfile.ZipFile(io.BytesIO(files.pop(path))) as nested:
                system = ET.fromstring(nested.read(variant or "SystemStructure.ssd")).find("ssd:System", NS)
                for item in nested.namelist():
                    if item.startswith("resources/"):
                        files[f"resources/{name}/{item[len('resources/'):]}"] = nested.read(item)
            system.set("name", name)
            for element in system.iter():
                source = element.get("source")
                if source and source.startswith("resources/"):
                    element.set("source", f"resources/{name}/{source[len('resources/'):]}")
            parent.insert(list(parent).index(component), system)
            parent.remove(component)
    with zipfile.ZipFile(out, "w") as dst:
        dst.writestr("SystemStructure.ssd", ET.tostring(root, xml_declaration=True, encoding="UTF-8"))
        for item, data in files.items():
            dst.writestr(item, data)
    return out


def xmllint(text: bytes, tmp_path: Path, name: str):
    (tmp_path / name).write_bytes(text)
    proc = subprocess.run(["xmllint", "--noout", "--schema", str(SCHEMA), str(tmp_path / name)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


@pytest.fixture(scope="module")
def outer_ssp(ssp, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("outer") / "Telescope.ssp"
    with zipfile.ZipFile(ssp) as z:
        subsystem = z.read("Subsystem.ssd")
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", outer_ssd(subsystem))
        z.writestr("resources/ShutterPointing.ssp", ssp.read_bytes())
    return path


def test_both_variants_and_the_including_system_validate_against_the_ssp_schema(ssp, outer_ssp, tmp_path):
    with zipfile.ZipFile(ssp) as z:
        assert {"SystemStructure.ssd", "Subsystem.ssd"} <= set(z.namelist())
        for name in ("SystemStructure.ssd", "Subsystem.ssd"):
            xmllint(z.read(name), tmp_path, name)
    with zipfile.ZipFile(outer_ssp) as z:
        xmllint(z.read("SystemStructure.ssd"), tmp_path, "Telescope.ssd")


def test_the_subsystem_shows_omega_in_and_the_pointing_figures_out_each_connected_inside(ssp):
    with zipfile.ZipFile(ssp) as z:
        default = ET.fromstring(z.read("SystemStructure.ssd"))
        root = ET.fromstring(z.read("Subsystem.ssd"))
    assert default.find("ssd:System/ssd:Connectors", NS) is None, "libcosim refuses system connectors: the default has none"
    system = root.find("ssd:System", NS)
    connectors = {c.get("name"): (c.get("kind"), c[0].tag.split("}")[1], c[0].get("unit"))
                  for c in system.findall("ssd:Connectors/ssd:Connector", NS)}
    assert connectors["omega"] == ("input", "Real", "rad/s")
    for name in OUTPUTS[:5]:
        assert connectors[name] == ("output", "Real", "arcsec"), name
    assert connectors["psf.ree80_ok"] == ("output", "Boolean", None)
    wires = [(k.get("startElement"), k.get("startConnector"), k.get("endElement"), k.get("endConnector"))
             for k in system.findall("ssd:Connections/ssd:Connection", NS)]
    assert (None, "omega", "shutter", "omega") in wires
    for name, (kind, _, _) in connectors.items():
        if kind == "output":
            assert ("pointing", name, None, name) in wires, name
    # Every unit a connector names is defined, with its SI exponents (arcsec: rad × π/648000).
    units = {u.get("name"): u.find("ssc:BaseUnit", NS).attrib for u in root.findall("ssd:Units/ssc:Unit", NS)}
    assert units["rad/s"] == {"s": "-1", "rad": "1"}
    assert units["arcsec"]["rad"] == "1" and float(units["arcsec"]["factor"]) == pytest.approx(np.pi / 648000, rel=1e-15)
    named = {c[0].get("unit") for c in root.iter(SSD + "Connector") if c[0].get("unit")}
    assert named <= set(units)


def run(path, **kwargs):
    return simulate_ssp(str(path), stop_time=STOP, step_size=STEP, **kwargs)


def test_a_system_that_includes_the_ssp_as_one_component_runs_as_the_subsystem_does(ssp, outer_ssp, tmp_path):
    alone = run(with_default(ssp, "Subsystem.ssd", tmp_path / "alone.ssp"))
    nested = run(inline(outer_ssp, tmp_path / "inlined.ssp"))
    assert len(nested) == len(alone) == round(STOP / STEP)
    for name in OUTPUTS:
        np.testing.assert_array_equal(nested[name], alone[name], err_msg=name)
    # The built-in stroke moves the line of sight by micro-arcseconds, and the jitter grows with it.
    assert np.abs(alone["los.y"]).max() > 1e-6 and alone["jitter.rms_y"][-1] > 0


def test_the_outer_systems_omega_drives_the_shutter_inside(ssp, outer_ssp, tmp_path):
    # With drive.source = 0 the shutter turns at the system's input omega.
    from_input = ParameterSet(parameters=[Parameter(name="unit.shutter.drive.source", type="Integer", value=0)])
    alone_input = ParameterSet(parameters=[Parameter(name="shutter.drive.source", type="Integer", value=0)])
    inlined = inline(outer_ssp, tmp_path / "inlined.ssp")
    ramp = {"omega": lambda t: min(t, 0.2) * 5.0}
    nested = run(inlined, parameter_set=from_input, input=ramp)
    alone = run(with_default(ssp, "Subsystem.ssd", tmp_path / "alone.ssp"), parameter_set=alone_input, input=ramp)
    still = run(inlined, parameter_set=from_input)
    for name in OUTPUTS:
        np.testing.assert_array_equal(nested[name], alone[name], err_msg=name)
    assert np.abs(still["los.y"]).max() < 1e-3 * np.abs(nested["los.y"]).max(), "at rest the line of sight stays put"
