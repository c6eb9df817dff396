"""Where the project's files are found, and which imports stay light and file-free."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from localnav_ros.paths import CONFIG_DIR, PROJECT_ROOT, SCHEMA_ROOT, git_revision

ROOT = Path(__file__).resolve().parents[1]


def python(code: str, *flags: str, **env: str) -> str:
    """Run code in a fresh interpreter (imports counted from nothing); its stdout."""
    proc = subprocess.run([sys.executable, *flags, "-c", code], capture_output=True, text=True, timeout=120, cwd="/",
                          env={"PATH": "/usr/bin:/bin", "PYTHONDONTWRITEBYTECODE": "1", **env})
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout.strip()


def test_the_checkout_is_the_default_root():
    assert PROJECT_ROOT == ROOT
    assert (CONFIG_DIR / "sim.yaml").is_file() and (SCHEMA_ROOT / "localnav_msgs" / "msg").is_dir()


def test_localnav_root_names_another_root(tmp_path):
    printed = python("from localnav_ros import paths, vocab; print(paths.CONFIG_DIR); print(vocab.DEFAULT_LABELSPACE)",
                     LOCALNAV_ROOT=str(tmp_path), PYTHONPATH=str(ROOT))
    assert printed.splitlines() == [str(tmp_path / "config"), str(tmp_path / "config/label_spaces/localnav_mpcat40.yaml")]


def test_git_revision_names_the_checkout_head():
    revision = git_revision()
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    assert revision.removesuffix("-dirty") == head


def test_git_revision_outside_git_is_unknown(tmp_path):
    assert git_revision(tmp_path) == "unknown"


def test_the_scene_graph_imports_from_a_package_outside_a_checkout_and_reads_no_file(tmp_path):
    shutil.copytree(ROOT / "localnav_ros", tmp_path / "site" / "localnav_ros",
                    ignore=shutil.ignore_patterns("__pycache__", "*.gguf", "*.pt"))
    audit = (
        "import sys\n"
        "opened = []\n"
        "sys.addaudithook(lambda event, args: opened.append(str(args[0])) if event == 'open' else None)\n"
        "import localnav_ros.scene_graph\n"
        "print(localnav_ros.scene_graph.__file__)\n"
        "print('\\n'.join(p for p in opened if 'localnav_ros' in p and '__pycache__' not in p and not p.endswith('.py')))\n"
    )
    # -S: no site hook, so the editable install cannot point the import back at this checkout.
    site_packages = next(p for p in sys.path if p.endswith("site-packages"))
    printed = python(audit, "-S", PYTHONPATH=f"{tmp_path / 'site'}:{site_packages}").splitlines()
    assert printed == [str(tmp_path / "site" / "localnav_ros" / "scene_graph" / "__init__.py")]


def test_the_navigator_loads_no_torch_and_the_planner_only_for_torch_weights():
    code = ("import sys; import localnav_ros.navigator, localnav_ros.planner; print('torch' in sys.modules); "
            "from localnav_ros.planner.model import DEFAULT_WEIGHTS, SruPlanner; print('torch' in sys.modules); "
            "SruPlanner.load(DEFAULT_WEIGHTS); print('torch' in sys.modules)")
    assert python(code, PYTHONPATH=str(ROOT)).splitlines() == ["False", "False", "True"]


def built_wheel(destination: Path) -> Path:
    """The project's wheel, built from a copy of its sources (the checkout gets no build/ folder)."""
    source = destination / "source"
    source.mkdir()
    for name in ("pyproject.toml", "setup.py", "setup.cfg", "package.xml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    for folder in ("resource", "launch", "config", "msg_schemas", "nodes", "localnav_ros"):
        shutil.copytree(ROOT / folder, source / folder, ignore=shutil.ignore_patterns("__pycache__", "*.gguf", "*.pt"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                    str(destination / "dist"), str(source)], check=True, capture_output=True, timeout=300)
    (wheel,) = (destination / "dist").glob("localnav_ros-*.whl")
    return wheel


def install_wheel(wheel: Path, prefix: Path) -> Path:
    """The wheel unpacked as an installer lays it out under prefix; its site-packages folder.

    By hand, not with pip: `pip install --prefix` would also uninstall the project's editable
    install from the running environment.
    """
    site_packages = prefix / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
    data = f"{wheel.name.split('-')[0]}-{wheel.name.split('-')[1]}.data/data/"
    with zipfile.ZipFile(wheel) as archive:
        for name in archive.namelist():
            target = prefix / name.removeprefix(data) if name.startswith(data) else site_packages / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(archive.read(name))
    return site_packages


def test_a_wheel_installed_elsewhere_finds_its_config_and_messages_without_the_checkout(tmp_path):
    prefix = tmp_path / "prefix"
    installed = install_wheel(built_wheel(tmp_path), prefix)
    audit = (
        "import sys\n"
        "opened = []\n"
        "sys.addaudithook(lambda event, args: opened.append(str(args[0])) if event == 'open' else None)\n"
        "from localnav_ros import msgs, paths, vocab\n"
        "print(paths.PROJECT_ROOT)\n"
        "print(len(msgs.typestore().fielddefs['localnav_msgs/msg/Decision'][1]) > 0)\n"
        "print(vocab.load_labelspace().names[1] != '')\n"
        f"print([p for p in opened if p.startswith({str(ROOT)!r}) and not p.startswith({str(ROOT / '.venv')!r})])\n"
    )
    site_packages = next(p for p in sys.path if p.endswith("site-packages"))
    printed = python(audit, "-S", PYTHONPATH=f"{installed}:{site_packages}").splitlines()
    assert printed == [str(prefix / "share" / "localnav_ros"), "True", "True", "[]"]
    assert (prefix / "share" / "localnav_ros" / "launch" / "graph.launch.py").is_file()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / "localnav_ros").is_file()
    (entry_points,) = installed.glob("localnav_ros-*.dist-info/entry_points.txt")
    assert "scene_graph_builder = nodes.scene_graph_builder:main" in entry_points.read_text()
