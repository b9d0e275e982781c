"""The engine is type-checked, strict, with the settings `make lint` runs (issue 13, item 8)."""

import pathlib
import subprocess
import sys
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _mypy(*args: str) -> subprocess.CompletedProcess[str]:
    mypy = pathlib.Path(sys.executable).with_name("mypy")
    return subprocess.run([str(mypy), *args], cwd=ROOT, capture_output=True, text=True, check=False)


def test_engine_passes_mypy_with_the_project_settings() -> None:
    result = _mypy()
    assert result.returncode == 0, result.stdout + result.stderr
    # every module of the engine is checked
    n_modules = len(list((ROOT / "engine").rglob("*.py")))
    assert f"no issues found in {n_modules} source files" in result.stdout


def test_the_project_settings_are_strict(tmp_path: pathlib.Path) -> None:
    # an unannotated function passes mypy's defaults and fails strict
    probe = tmp_path / "probe.py"
    probe.write_text("def twice(x):\n    return 2 * x\n")
    result = _mypy("--no-incremental", str(probe))
    assert result.returncode == 1, result.stdout + result.stderr
    assert "Function is missing a type annotation" in result.stdout


def test_no_engine_module_is_silenced() -> None:
    # every engine module passes strict: none may be switched off by an override
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["mypy"]
    assert config["strict"] is True
    assert config["files"] == ["engine"]
    for override in config.get("overrides", []):
        assert not override.get("ignore_errors"), override
        assert not override.get("disable_error_code"), override
