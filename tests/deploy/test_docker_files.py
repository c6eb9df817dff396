"""Static checks of docker/: what the images copy, use, build from and run exists and agrees.

No Docker engine runs here, so the images are not built; docs/DEPLOYMENT.md says what to expect.
What a build would find out first is checked instead: every file a Dockerfile copies exists and is
not left out of the build context, every `${VAR}` it uses is declared where Docker expands it,
every build arg compose passes is one the Dockerfile takes, every image a Dockerfile starts from
is built first by compose or is an outside base, and the versions pinned twice agree.
"""

import fnmatch
import os
import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import tomllib
import yaml
from declared import PROJECT_ROOT

DOCKER = PROJECT_ROOT / "docker"
DOCKERFILES = sorted(p for p in DOCKER.glob("Dockerfile.*") if p.suffix != ".dockerignore")
COMPOSE = DOCKER / "compose.handheld.yaml"
OUR_IMAGES = "localnav-ros:"
"""Image names we build; any other image a Dockerfile starts from is an outside base."""
ENV_FROM_ELSEWHERE = {"PATH", "AMENT_PREFIX_PATH"}
"""Variables the base image (PATH) or a ROS setup.bash sourced in the same RUN sets."""
RMW = "rmw_cyclonedds_cpp"
_VARIABLE = re.compile(r"(?<!\\)\$\{([A-Z][A-Z0-9_]*)[}:]|(?<!\\)\$([A-Z][A-Z0-9_]*)")
"""`${NAME}`, `${NAME:-x}` or `$NAME`, not escaped (`\\${NAME}` is text for sed); lower case is shell-local."""


@dataclass
class Dockerfile:
    """One Dockerfile as Docker reads it: continuation lines joined, comments dropped."""

    path: Path
    instructions: list[tuple[str, str]]
    global_args: dict[str, str | None] = field(default_factory=dict)
    """ARGs before FROM (usable in FROM only) and their defaults."""
    stage_args: dict[str, str | None] = field(default_factory=dict)
    env: dict[str, str] = field(default_factory=dict)

    def arguments(self, keyword: str) -> list[str]:
        """The arguments of every `keyword` instruction, in order."""
        return [rest for word, rest in self.instructions if word == keyword]

    @property
    def base(self) -> str:
        """The single FROM's image with its ARG default filled in."""
        (image,) = self.arguments("FROM")
        return _VARIABLE.sub(lambda m: self.global_args[m.group(1) or m.group(2)] or "", image.split()[0])


def _declarations(text: str) -> dict[str, str | None]:
    """NAME -> value of the `NAME=value` items of an ENV or ARG; None for an ARG without a default."""
    return {name: value if sep else None for name, sep, value in (item.partition("=") for item in text.split())}


def read_dockerfile(path: Path) -> Dockerfile:
    """Parse `path` into instructions and its ARG and ENV declarations."""
    joined = re.sub(r"\\\n", " ", "\n".join(line for line in path.read_text().splitlines()
                                            if not line.lstrip().startswith("#")))
    instructions = [(line.split(maxsplit=1)[0].upper(), line.split(maxsplit=1)[1]) for line in joined.splitlines()
                    if line.strip()]
    parsed = Dockerfile(path, instructions)
    seen_from = False
    for word, rest in instructions:
        seen_from |= word == "FROM"
        if word == "ARG":
            (parsed.stage_args if seen_from else parsed.global_args).update(_declarations(rest))
        elif word == "ENV":
            parsed.env.update({k: v or "" for k, v in _declarations(rest).items()})
    return parsed


def dockerfile(name: str) -> Dockerfile:
    return read_dockerfile(DOCKER / name)


def compose_services() -> dict[str, dict]:
    return yaml.safe_load(COMPOSE.read_text())["services"]


def build_args(service: dict) -> dict[str, str | None]:
    """A compose service's build args: list items `K=V` or `K` (taken from the shell, if set), or a mapping."""
    args = service["build"].get("args", {})
    if isinstance(args, dict):
        return args
    return {name: value if sep else None for name, sep, value in (item.partition("=") for item in args)}


def ignored(path: str, patterns: list[str]) -> bool:
    """Whether a .dockerignore with `patterns` leaves `path` (or a folder above it) out of the context.

    A pattern matches from the context root; `**/name` matches a path component at any depth.
    """
    parts = Path(path).parts
    prefixes = ["/".join(parts[:i]) for i in range(1, len(parts) + 1)]
    return any(any(fnmatch.fnmatch(part, p[3:]) for part in parts) if p.startswith("**/")
               else any(fnmatch.fnmatch(prefix, p) for prefix in prefixes) for p in patterns)


def built_as(image: str) -> Path | None:
    """The Dockerfile whose header builds `image` (`docker build -f docker/<it> -t <image> `), if any."""
    return next((p for p in DOCKERFILES if f"docker build -f docker/{p.name} -t {image} " in p.read_text()), None)


def ignore_patterns(path: Path) -> list[str]:
    """The patterns of the Dockerfile-specific ignore file BuildKit reads for `path`."""
    ignore = path.with_name(path.name + ".dockerignore")
    return [line.strip() for line in ignore.read_text().splitlines() if line.strip() and not line.startswith("#")]


def test_every_dockerfile_copies_only_what_the_repository_has_and_the_context_keeps():
    assert {p.name for p in DOCKERFILES} == {"Dockerfile.jetson", "Dockerfile.dev", "Dockerfile.zed"}
    for path in DOCKERFILES:
        patterns = ignore_patterns(path)
        for copy in read_dockerfile(path).arguments("COPY"):
            *sources, _ = copy.split()
            for source in sources:
                assert (PROJECT_ROOT / source).exists(), f"{path.name} copies {source}, which does not exist"
                assert source == "." or not ignored(source, patterns), f"{path.name}.dockerignore drops {source}"


def test_images_that_copy_the_repository_leave_the_virtualenv_and_models_out():
    for name in ("Dockerfile.jetson", "Dockerfile.dev"):
        patterns = ignore_patterns(DOCKER / name)
        assert all(ignored(p, patterns) for p in (".venv/lib", "models/vlm/model.gguf", "localnav_ros/__pycache__"))
        assert not any(ignored(p, patterns) for p in ("msg_schemas/localnav_msgs", "launch/handheld.launch.py",
                                                      "docker/entrypoint.sh", "pyproject.toml", ".git/HEAD"))
    assert ignore_patterns(DOCKER / "Dockerfile.zed") == ["*"] and not dockerfile("Dockerfile.zed").arguments("COPY")


@pytest.mark.parametrize("path", DOCKERFILES, ids=lambda p: p.name)
def test_every_variable_a_dockerfile_uses_is_declared_where_docker_expands_it(path):
    parsed = read_dockerfile(path)
    parent = built_as(parsed.base)
    inherited = set(read_dockerfile(parent).env) if parent else set()
    for word, rest in parsed.instructions:
        used = {a or b for a, b in _VARIABLE.findall(rest)}
        if word == "FROM":
            assert used <= set(parsed.global_args), f"{path.name}: FROM uses {used - set(parsed.global_args)}"
        elif word != "ARG":
            known = set(parsed.stage_args) | set(parsed.env) | inherited | ENV_FROM_ELSEWHERE
            assert used <= known, f"{path.name}: {word} uses {sorted(used - known)}, declared by no ARG or ENV"
    text_after_from = " ".join(rest for word, rest in parsed.instructions if word not in ("ARG", "FROM"))
    unused = {a for a in parsed.stage_args if f"${{{a}}}" not in text_after_from}
    assert not unused, f"{path.name} declares build args it never uses: {sorted(unused)}"


def test_compose_passes_only_build_args_its_dockerfiles_declare():
    for name, service in compose_services().items():
        parsed = read_dockerfile(PROJECT_ROOT / service["build"]["dockerfile"])
        declared = set(parsed.global_args) | set(parsed.stage_args)
        assert set(build_args(service)) <= declared, f"service {name} passes {set(build_args(service)) - declared}"


def test_every_image_a_dockerfile_starts_from_is_built_first_or_is_an_outside_base():
    services = compose_services()
    built_by = {s["image"]: s["build"]["dockerfile"] for s in services.values()}
    for name, service in services.items():
        parsed = read_dockerfile(PROJECT_ROOT / service["build"]["dockerfile"])
        (variable,) = re.findall(r"\$\{(\w+)\}", parsed.arguments("FROM")[0]) or [None]
        passed = build_args(service).get(variable)
        base = passed or parsed.base
        contexts = service["build"].get("additional_contexts", {})
        assert not passed or passed in contexts, f"service {name} starts from {passed}, which is no build context"
        if base in contexts:
            source = contexts[base].removeprefix("service:")
            assert contexts[base].startswith("service:") and source != name and "build" in services[source]
        else:
            assert not base.startswith(OUR_IMAGES), f"service {name} starts from {base} without building it first"
        if parsed.base.startswith(OUR_IMAGES):  # a plain `docker build` of this Dockerfile needs that image
            assert parsed.base in built_by, f"{parsed.path.name} starts from {parsed.base}, which nothing builds"
            assert built_as(parsed.base) == PROJECT_ROOT / built_by[parsed.base]


def test_compose_build_and_start_dependencies_have_no_cycle():
    services = compose_services()
    edges = {name: set(s.get("depends_on", [])) | {c.removeprefix("service:") for c in
             s["build"].get("additional_contexts", {}).values() if c.startswith("service:")}
             for name, s in services.items()}

    def reaches(start: str, goal: str, seen: frozenset[str] = frozenset()) -> bool:
        return any(n == goal or (n not in seen and reaches(n, goal, seen | {n})) for n in edges[start])

    assert not [name for name in services if reaches(name, name)]


def test_the_jetson_image_builds_llama_cpp_with_cuda_for_orin_and_our_messages_with_colcon():
    parsed = dockerfile("Dockerfile.jetson")
    text = parsed.path.read_text()
    assert parsed.stage_args["CUDA_ARCHITECTURES"] == "87"
    assert text.count("-DGGML_CUDA=on") == 2 and text.count("-DCMAKE_CUDA_ARCHITECTURES=${CUDA_ARCHITECTURES}") == 2
    assert 'CMAKE_ARGS="-DGGML_CUDA=on -DCMAKE_CUDA_ARCHITECTURES=${CUDA_ARCHITECTURES}"' in text
    assert "--no-binary llama-cpp-python" in text  # a pip index's prebuilt wheel would skip CMAKE_ARGS
    assert "COPY msg_schemas /opt/localnav_ws/src/msg_schemas" in text and "colcon build" in text
    assert all((PROJECT_ROOT / "msg_schemas" / pkg / "package.xml").is_file()
               for pkg in ("localnav_msgs", "hydra_msgs", "unitree_api"))


def _pyproject_requirement(name: str) -> str:
    dependencies = tomllib.loads((PROJECT_ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    (requirement,) = [d for d in dependencies if re.match(rf"{re.escape(name)}\s*[=<>!~]", d)]
    return requirement


def test_the_jetson_llama_cpp_python_is_the_version_pyproject_pins():
    pinned = _pyproject_requirement("llama-cpp-python").split("==")[1]
    assert dockerfile("Dockerfile.jetson").stage_args["LLAMA_CPP_PYTHON_VERSION"] == pinned
    assert '"llama-cpp-python==${LLAMA_CPP_PYTHON_VERSION}"' in (DOCKER / "Dockerfile.jetson").read_text()


def test_the_jetson_torch_is_a_cuda_build_in_pyprojects_range_from_a_named_index():
    parsed = dockerfile("Dockerfile.jetson")
    text = parsed.path.read_text()
    assert f'"{_pyproject_requirement("torch")}"' in text
    assert parsed.stage_args["TORCH_INDEX_URL"] and '--index-url "${TORCH_INDEX_URL}"' in text
    assert text.count("python3 /usr/local/bin/torch_has_cuda.py") == 2  # before installing, and after the project


def test_the_torch_check_tells_a_cuda_torch_from_a_cpu_one(tmp_path):
    def run(path: Path) -> int:
        env = {**os.environ, "PYTHONPATH": str(path)}
        return subprocess.run([sys.executable, str(DOCKER / "torch_has_cuda.py")], env=env, cwd=tmp_path).returncode

    (tmp_path / "cuda" / "torch" / "lib").mkdir(parents=True)
    (tmp_path / "cuda" / "torch" / "__init__.py").write_text("raise ImportError('must not be imported')\n")
    (tmp_path / "cuda" / "torch" / "lib" / "libtorch_cuda.so").write_bytes(b"")
    (tmp_path / "cpu" / "torch" / "lib").mkdir(parents=True)
    (tmp_path / "cpu" / "torch" / "__init__.py").write_text("")
    assert (run(tmp_path / "cuda"), run(tmp_path / "cpu")) == (0, 1)


def test_every_image_and_the_compose_file_use_cyclone_dds():
    jetson = dockerfile("Dockerfile.jetson")
    assert jetson.env["RMW_IMPLEMENTATION"] == dockerfile("Dockerfile.dev").env["RMW_IMPLEMENTATION"] == RMW
    assert f"/ros2_install.sh {RMW}" in jetson.path.read_text()  # jetson-containers' Jazzy has Fast DDS only
    assert "ros-jazzy-rmw-cyclonedds-cpp" in (DOCKER / "Dockerfile.dev").read_text()
    assert "RMW_IMPLEMENTATION" not in dockerfile("Dockerfile.zed").env  # inherited from the Jetson image
    for service in compose_services().values():
        assert service["environment"]["RMW_IMPLEMENTATION"] == RMW


def test_the_zed_image_builds_the_wrapper_with_the_dependencies_its_own_repos_file_lists():
    parsed = dockerfile("Dockerfile.zed")
    text = parsed.path.read_text()
    assert parsed.stage_args["ZED_SDK_RUN_URL"] is None and 'test -n "${ZED_SDK_RUN_URL}"' in text
    assert re.fullmatch(r"v5\.(4\.[1-9]|[5-9]\.\d+)", parsed.stage_args["ZED_WRAPPER_REF"])  # has the repos file
    assert "zed-ros2-wrapper/docker/scripts/zed-wrapper-deps.repos" in text and "vcs import" in text
    assert "rosdep install" in text and "colcon build" in text and "--packages-up-to zed_wrapper" in text
    zed = compose_services()["zed"]
    assert "ZED_SDK_RUN_URL" in build_args(zed) and build_args(zed)["ZED_SDK_RUN_URL"] is None  # from the shell


def test_the_images_enter_through_the_entrypoint_they_copy_and_mount_models_bags_and_outputs():
    for name in ("Dockerfile.jetson", "Dockerfile.dev"):
        parsed = dockerfile(name)
        (entrypoint,) = re.findall(r'\["([^"]+)"\]', parsed.arguments("ENTRYPOINT")[0])
        root = parsed.env["LOCALNAV_ROOT"]
        assert "COPY . ${LOCALNAV_ROOT}" in parsed.path.read_text() and entrypoint.startswith(root + "/")
        script = PROJECT_ROOT / entrypoint.removeprefix(root + "/")
        assert script.is_file() and os.access(script, os.X_OK), f"{name}: {entrypoint} is no executable in the repo"
        assert 'VOLUME ["/models", "/bags", "/data"]' in parsed.path.read_text()
    assert not dockerfile("Dockerfile.zed").arguments("ENTRYPOINT")  # the Jetson image's, which sources ZED_WS
    assert "ZED_WS" in dockerfile("Dockerfile.zed").env and "${ZED_WS}/install/setup.bash" in \
        (DOCKER / "entrypoint.sh").read_text()


def test_the_entrypoint_is_valid_bash_and_executable():
    entrypoint = DOCKER / "entrypoint.sh"
    assert os.access(entrypoint, os.X_OK)
    subprocess.run(["bash", "-n", str(entrypoint)], check=True)


def test_the_handheld_compose_file_starts_a_launch_file_with_arguments_it_declares(launches):
    compose = compose_services()
    for service in compose.values():
        assert (PROJECT_ROOT / service["build"]["dockerfile"]).is_file()
        assert (COMPOSE.parent / service["build"]["context"]).resolve() == PROJECT_ROOT
    launch_name, *arguments = compose["localnav"]["command"]
    declared = launches[f"{launch_name}.launch.py"].declared_arguments | launches["graph.launch.py"].declared_arguments
    assert {a.split(":=")[0] for a in arguments} <= declared
    assert any(v.endswith(":/models:ro") for v in compose["localnav"]["volumes"])
