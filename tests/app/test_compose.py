"""docker-compose.yml and the Dockerfile: structure, and commands that name real entry points.

No Docker engine runs here, so this checks what can be checked without one.
"""

from __future__ import annotations

import pathlib
import re

import click
import pytest
import yaml

from app.cli import COMMANDS, cli

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def compose() -> dict:
    return yaml.safe_load((ROOT / "docker-compose.yml").read_text())


def _check_legpress_command(command: list[str]) -> None:
    assert command[0] == "legpress", command
    name, args = command[1], command[2:]
    assert name in COMMANDS, f"{name} is not a legpress command"
    sub = cli.get_command(click.Context(cli), name)
    assert sub is not None
    sub.make_context(name, list(args))  # raises on an unknown option


def test_services_and_their_commands(compose: dict) -> None:
    services = compose["services"]
    assert {"db", "redis", "web", "worker"} <= set(services)
    assert services["db"]["image"].startswith("postgres")
    assert services["redis"]["image"].startswith("redis")
    for name in ("web", "worker", "migrate"):
        _check_legpress_command(services[name]["command"])
    # One image for the app: built once, used by every app service.
    images = {services[n].get("image") for n in ("web", "worker", "migrate")}
    assert images == {"legpress:latest"} and "build" in services["web"]


def test_workers_scale_and_everything_has_a_healthcheck(compose: dict) -> None:
    services = compose["services"]
    worker = services["worker"]
    assert "container_name" not in worker and "ports" not in worker  # --scale worker=4
    for name in ("db", "redis", "web", "worker"):
        assert services[name]["healthcheck"]["test"], name
    assert "pgdata" in compose["volumes"]
    assert any(v.startswith("pgdata:") for v in services["db"]["volumes"])


def test_settings_come_from_the_environment(compose: dict) -> None:
    for name in ("web", "worker"):
        env = compose["services"][name]["environment"]
        assert env["LEGPRESS_ENV"] == "production"
        assert env["LEGPRESS_SECRET_KEY"].startswith("${LEGPRESS_SECRET_KEY:?")
        assert env["LEGPRESS_DATABASE_URL"].startswith("postgresql+psycopg://")
        assert env["LEGPRESS_REDIS_URL"].startswith("redis://redis:")
        assert "@db:" in env["LEGPRESS_DATABASE_URL"]


def test_the_https_proxy_is_opt_in_and_forwards_to_the_web_app(compose: dict) -> None:
    services = compose["services"]
    proxy = services["proxy"]
    assert proxy["profiles"] == ["https"]  # `docker compose up` alone runs no proxy
    command = proxy["command"]
    assert command[:2] == ["caddy", "reverse-proxy"]
    assert command[command.index("--to") + 1] == "web:8000"
    assert command[command.index("--from") + 1].startswith("${LEGPRESS_DOMAIN:-")
    assert {"80:80", "443:443"} <= set(proxy["ports"])
    env = services["web"]["environment"]
    assert env["LEGPRESS_FORWARDED_ALLOW_IPS"] == "${LEGPRESS_FORWARDED_ALLOW_IPS:-}"
    assert services["web"]["ports"] == ["${LEGPRESS_BIND:-0.0.0.0}:${LEGPRESS_PORT:-8000}:8000"]


def test_dockerfile_copies_real_paths_and_runs_a_real_command() -> None:
    text = (ROOT / "Dockerfile").read_text()
    for source in re.findall(r"^COPY (.+) \./?\S*$", text, flags=re.M):
        for path in source.split():
            assert (ROOT / path).exists(), f"Dockerfile copies missing {path}"
    cmd = re.search(r"^CMD (\[.*\])$", text, flags=re.M)
    assert cmd is not None
    _check_legpress_command(yaml.safe_load(cmd.group(1)))
    assert "/healthz" in text
