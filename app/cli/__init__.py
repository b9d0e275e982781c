"""The ``legpress`` command.

Each sub-command lives in its own module under ``app.cli`` and is imported
only when it runs, so ``legpress simulate`` does not pay for the web stack.
Every failure a user can cause ends with exit status 2 and one line on
stderr, never a traceback.
"""

from __future__ import annotations

import importlib
import importlib.util
import sys

import click

from app.core.errors import AppError
from engine.errors import LegpressError

# name -> "module:function"; a module that does not exist yet is not listed.
COMMANDS: dict[str, str] = {
    "simulate": "app.cli.simulate:simulate",
    "figures": "app.cli.figures:figures",
    "analyze": "app.cli.analyze:analyze",
    "fit": "app.cli.fit:fit",
    "serve": "app.cli.service:serve",
    "worker": "app.cli.service:worker",
    "migrate": "app.cli.service:migrate",
    "create-coach": "app.cli.service:create_coach",
    "create-token": "app.cli.service:create_token",
    "demo": "app.cli.service:demo",
    "reprocess": "app.cli.service:reprocess",
    "backup": "app.cli.service:backup",
    "restore": "app.cli.service:restore",
}

EXIT_USAGE = 2


class LazyGroup(click.Group):
    """A group whose commands are imported on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(name for name, target in COMMANDS.items() if _module_exists(target))

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        target = COMMANDS.get(cmd_name)
        if target is None or not _module_exists(target):
            return None
        module_name, attr = target.split(":")
        return getattr(importlib.import_module(module_name), attr)


def _module_exists(target: str) -> bool:
    return importlib.util.find_spec(target.split(":")[0]) is not None


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="legpress")
def cli() -> None:
    """legpress: fast-twitch fraction and strength from one leg-press test."""


def fail(message: str) -> None:
    """Print one line on stderr and exit with status 2."""
    click.echo(f"legpress: error: {message}", err=True)
    sys.exit(EXIT_USAGE)


def main(argv: list[str] | None = None) -> None:
    """Entry point of the console script."""
    try:
        result = cli.main(args=argv, prog_name="legpress", standalone_mode=False)
    except click.exceptions.Abort:
        fail("aborted")
    except click.UsageError as exc:
        fail(_one_line(exc.format_message()))
    except click.ClickException as exc:
        fail(_one_line(exc.format_message()))
    except (LegpressError, AppError) as exc:
        fail(_one_line(str(exc)))
    except KeyboardInterrupt:
        fail("interrupted")
    sys.exit(result if isinstance(result, int) else 0)


def _one_line(text: str) -> str:
    return " ".join(text.split())
