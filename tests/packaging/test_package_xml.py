"""package.xml dependencies: every key one rosdep resolves on Ubuntu 24.04 for Jazzy, and every
import of a package's Python code declared in its package.xml.

rosdep cannot run here (no network for `rosdep update`), so the keys are checked against a copy of
the rosdistro entries they use (rosdep_keys.yaml beside this file, with the commit it was copied
from): a key that is neither a package of this workspace, a package released for Jazzy, nor a
rosdep/python.yaml key with an Ubuntu rule fails here, as `rosdep install` would fail there.
"""
import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
KEYS = yaml.safe_load((Path(__file__).parent / "rosdep_keys.yaml").read_text())
#: package.xml -> the Python sources of that package
PACKAGES = {ROOT / "src" / "package.xml": [ROOT / "src" / "tti_core"]} | {
    ROOT / name / "package.xml": [ROOT / name / name, ROOT / name / "launch"]
    for name in ("tti_ros", "tti_sensor_sim", "tti_estimator", "tti_bringup")}
DEPEND_TAGS = ("depend", "build_depend", "build_export_depend", "buildtool_depend", "buildtool_export_depend",
               "exec_depend", "test_depend", "doc_depend")
EXEC_TAGS = ("depend", "exec_depend")


def package_xml(path: Path) -> tuple[str, dict[str, set[str]]]:
    """(package name, dependency tag -> keys)."""
    root = ET.parse(path).getroot()
    deps = {tag: {el.text.strip() for el in root.findall(tag)} for tag in DEPEND_TAGS}
    return root.findtext("name"), deps


WORKSPACE = {package_xml(path)[0] for path in [*PACKAGES, ROOT / "tti_msgs" / "package.xml"]}


def third_party_imports(paths) -> set[str]:
    """Top-level names of every module imported by the .py files under paths (stdlib left out)."""
    found = set()
    for base in paths:
        for path in base.rglob("*.py") if base.is_dir() else []:
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.Import):
                    found |= {alias.name.split(".")[0] for alias in node.names}
                elif isinstance(node, ast.ImportFrom) and node.level == 0:
                    found.add(node.module.split(".")[0])
    return {name for name in found if name not in sys.stdlib_module_names}


def key_of_import(module: str) -> str | None:
    """The rosdep key providing module: a ROS package is imported by its own name."""
    if module in WORKSPACE or module in KEYS["ros_packages"]:
        return module
    return next((key for key, rule in KEYS["system"].items() if module in rule["imports"]), None)


@pytest.mark.parametrize("path", list(PACKAGES) + [ROOT / "tti_msgs" / "package.xml"], ids=lambda p: p.parent.name)
def test_every_key_resolves_for_jazzy_on_noble(path):
    _, deps = package_xml(path)
    keys = set().union(*deps.values())
    unknown = sorted(keys - WORKSPACE - set(KEYS["ros_packages"]) - set(KEYS["system"]))
    assert not unknown, f"{path.relative_to(ROOT)}: keys rosdistro does not define (or not yet copied into " \
                        f"rosdep_keys.yaml from it): {unknown}"


def test_every_system_key_has_an_ubuntu_rule():
    for key, rule in KEYS["system"].items():
        ubuntu = rule["ubuntu"]
        assert ubuntu.get("apt") or ubuntu.get("pip"), key
        assert key.endswith("-pip") or "apt" in ubuntu or key == "mcap-ros2-support", key


@pytest.mark.parametrize("path", list(PACKAGES), ids=lambda p: p.parent.name)
def test_every_import_is_declared(path):
    """What a package's code imports at run time is an exec_depend (or depend) of the package."""
    name, deps = package_xml(path)
    declared = set().union(*(deps[tag] for tag in EXEC_TAGS))
    missing = {}
    for module in sorted(third_party_imports(PACKAGES[path]) - {name} - set(KEYS["optional_imports"])):
        key = key_of_import(module)
        if key is None or key not in declared:
            missing[module] = key or "no rosdep key known"
    assert not missing, f"{path.relative_to(ROOT)} lacks exec_depend for imports: {missing}"


def test_the_tests_imports_are_declared_somewhere():
    """The suite's own imports (pytest, hypothesis, domain_coordinator, ...) are some package's keys."""
    local = {p.stem for p in (ROOT / "tests").rglob("*.py")}
    everything = set().union(*(set().union(*package_xml(p)[1].values()) for p in PACKAGES))
    missing = sorted(m for m in third_party_imports([ROOT / "tests"]) - local - set(KEYS["optional_imports"])
                     if key_of_import(m) not in everything | WORKSPACE)
    assert not missing, f"imports of tests/ that no package.xml declares: {missing}"


def test_the_copied_keys_name_their_source():
    source = KEYS["source"]
    assert source["repository"] == "ros/rosdistro" and len(source["commit"]) == 40
    assert all(rule["file"] == "rosdep/python.yaml" for rule in KEYS["system"].values())
