"""The package as users install it: `ros2 run` layout in the venv, and a standard colcon build.

There is no ros2 CLI on PyPI. `ros2 run <pkg> <exe>` finds <prefix> through the ament index and runs
<prefix>/lib/<pkg>/<exe>; these tests do exactly that.
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import ROOT

NODES = [
    "feel_system",
    "model_computer",
    "model_following",
    "gust_estimator",
    "servo_emulator",
    "safety_trip",
    "airframe",
]


def _setup_nodes() -> dict[str, str]:
    tree = ast.parse((ROOT / "setup.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "NODES":
            return ast.literal_eval(node.value)
    raise AssertionError("setup.py has no NODES table")


def ros2_run_path(package: str, executable: str) -> Path:
    """What `ros2 run` resolves: the ament index gives the prefix, the executable is under lib/<pkg>."""
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix(package)) / "lib" / package / executable


def test_setup_declares_the_seven_nodes():
    declared = _setup_nodes()
    for name in NODES:
        assert name in declared, name
        module = declared[name].split(":")[0]
        assert module == f"tifs_vss.nodes.{name}"


@pytest.mark.parametrize("name", NODES)
def test_ros2_run_finds_each_node_in_the_venv(name):
    exe = ros2_run_path("tifs_vss", name)
    assert exe.exists(), exe
    assert os.access(exe, os.X_OK), exe


def test_tifs_command_is_on_the_path():
    assert shutil.which("tifs"), "tifs not on PATH"
    proc = subprocess.run(["tifs", "--help"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "trim" in proc.stdout


@pytest.mark.parametrize("name", NODES)
def test_node_executable_runs_without_traceback(name, ros_env):
    """Until a node is written it says so and exits non-zero; once written, --help exits 0."""
    proc = subprocess.run(
        [str(ros2_run_path("tifs_vss", name)), "--help"], capture_output=True, text=True, timeout=60, env=ros_env
    )
    assert "Traceback" not in proc.stderr, proc.stderr
    if proc.returncode != 0:
        assert "not implemented" in proc.stderr


@pytest.mark.slow
def test_pip_install_gives_a_working_tifs_outside_the_checkout(tmp_path):
    """`pip install .` into a venv of its own (offline: the build and the dependencies come from this venv, put on
    its path by a .pth file), then its `tifs` run from elsewhere with no ROS workspace on AMENT_PREFIX_PATH: the
    message definitions and the configuration come from the install's share/, and `tifs reduce` reduces a bag."""
    import sysconfig

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py = venv / "bin" / "python"
    site = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    Path(site, "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    install = [sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps", "--no-build-isolation"]
    proc = subprocess.run([*install, "--no-index", str(ROOT)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    env = {k: v for k, v in os.environ.items() if k not in ("AMENT_PREFIX_PATH", "PYTHONPATH", "VIRTUAL_ENV")}
    env.pop("TIFS_CONFIG_DIR", None)
    env["PATH"] = f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}"

    def run(*argv: str) -> subprocess.CompletedProcess:
        return subprocess.run(argv, capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path)

    where = run(
        str(py), "-c", "from tifs_vss.core.contract import config, msgdef; print(config.config_dir(), msgdef.msg_dir())"
    )
    assert where.returncode == 0, where.stderr
    assert all(Path(d).is_relative_to(venv) for d in where.stdout.split()), where.stdout
    version = run(str(venv / "bin" / "tifs"), "--version")
    assert version.returncode == 0 and version.stdout.startswith("tifs "), version.stderr
    reduced = run(str(venv / "bin" / "tifs"), "reduce", str(ROOT / "bags" / "aileron_step_sim"), "-o", "out", "--quiet")
    assert reduced.returncode == 0 and "Traceback" not in reduced.stderr, reduced.stderr
    assert (tmp_path / "out" / "index.html").is_file()


@pytest.mark.slow
def test_colcon_build_puts_executables_where_ros2_run_looks(tmp_path):
    """`colcon build --base-paths . tifs_msgs`, the documented build for users with colcon."""
    env = dict(os.environ)
    cmd = [
        "colcon",
        "--log-base",
        str(tmp_path / "log"),
        "build",
        "--base-paths",
        str(ROOT),
        str(ROOT / "tifs_msgs"),
        "--build-base",
        str(tmp_path / "build"),
        "--install-base",
        str(tmp_path / "install"),
        "--cmake-args",
        f"-DPython3_EXECUTABLE={sys.executable}",
        "-DBUILD_TESTING=OFF",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, env=env, timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    install = tmp_path / "install"
    for name in NODES:
        exe = install / "tifs_vss" / "lib" / "tifs_vss" / name
        assert exe.exists() and os.access(exe, os.X_OK), exe
    assert (install / "tifs_vss" / "share" / "ament_index" / "resource_index" / "packages" / "tifs_vss").exists()
    script = (
        f"source {install}/setup.bash && python -c "
        "'import tifs_msgs.msg, ament_index_python.packages as a; "
        'print(tifs_msgs.msg.__file__); print(a.get_package_prefix("tifs_vss"))\''
    )
    check = subprocess.run(["bash", "-c", script], capture_output=True, text=True, env=env, timeout=120)
    assert check.returncode == 0, check.stderr
    msg_file, prefix = check.stdout.strip().splitlines()[-2:]
    assert msg_file.startswith(str(install)), msg_file
    assert prefix == str(install / "tifs_vss"), prefix


# -- what the package declares against what its code imports ------------------------------------------------

NOT_ON_PYPI = {"launch", "launch_ros"}  # the launch file's; `tifs rig` is the tested path (docs/nodes_and_rig.md)
OPTIONAL = {  # imported only inside a guard that says what is missing
    "pygame": "the joystick pilot input (extra 'joystick')",
    "zstandard": "zstd-compressed bags (extra 'zstd')",
    "lz4": "mcap's own lz4 import, guarded",
    "backports": "zstd in mcap's reader, guarded",
    "compression": "zstd in mcap's reader on Python 3.14, guarded",
}


def _imports() -> dict[str, set[str]]:
    """Top-level module name -> the files of tifs_vss/ and launch/ that import it (absolute imports only)."""
    found: dict[str, set[str]] = {}
    files = sorted((ROOT / "tifs_vss").rglob("*.py")) + sorted((ROOT / "launch").glob("*.py"))
    for f in files:
        for node in ast.walk(ast.parse(f.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            for name in names:
                top = name.split(".")[0]
                if top not in sys.stdlib_module_names and top != "tifs_vss":
                    found.setdefault(top, set()).add(str(f.relative_to(ROOT)))
    return found


def _manifest_depends() -> set[str]:
    import xml.etree.ElementTree as ET

    root = ET.parse(ROOT / "package.xml").getroot()
    return {e.text.strip() for tag in ("depend", "exec_depend") for e in root.iter(tag)}


def _setup_requires() -> set[str]:
    tree = ast.parse((ROOT / "setup.py").read_text())
    call = next(n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "setup")
    kw = {k.arg: ast.literal_eval(k.value) for k in call.keywords if k.arg in ("install_requires", "extras_require")}
    extras = {r for reqs in kw.get("extras_require", {}).values() for r in reqs}
    return {r.lower() for r in kw["install_requires"]} | {r.lower() for r in extras}


def test_package_xml_declares_every_ros_package_the_code_imports_and_each_exists():
    """REP 149: every ROS package imported is an exec_depend, and every one declared is a real package (the
    ament index has it), apart from the launch file's two that PyPI does not carry."""
    from importlib.metadata import packages_distributions

    from ament_index_python.packages import get_packages_with_prefixes

    index = get_packages_with_prefixes()
    dists = packages_distributions()
    declared = _manifest_depends()
    ros = {
        m for m in _imports() if m in index or m in NOT_ON_PYPI or any(d.startswith("ros-") for d in dists.get(m, []))
    }
    assert not ros - declared, f"imported but not in package.xml: {sorted(ros - declared)}"
    ros_declared = {d for d in declared if not d.startswith("python3-")}
    assert not ros_declared - set(index) - NOT_ON_PYPI, f"no such package: {sorted(ros_declared - set(index))}"


def test_install_requires_covers_every_library_the_tools_import():
    """`pip install .` gives working tools: every third-party library imported is required or an extra."""
    from importlib.metadata import packages_distributions

    from ament_index_python.packages import get_packages_with_prefixes

    index, dists, required = get_packages_with_prefixes(), packages_distributions(), _setup_requires()
    missing = {}
    for module, files in _imports().items():
        if module in index or module in NOT_ON_PYPI or module in OPTIONAL:
            continue
        names = [d for d in dists.get(module, []) if not d.startswith("ros-")]
        if not names or not any(n.lower() in required for n in names):
            missing[module] = sorted(files)[:2]
    assert not missing, f"imported, not in setup.py install_requires/extras_require: {missing}"
