"""The ``magfin`` command line: parse, call the API, print JSON or a table, or write files.

One module per command group (:mod:`~magfin.cli.analysis_cmds`, :mod:`~magfin.cli.paper_cmds`,
:mod:`~magfin.cli.control_cmds`); :mod:`~magfin.cli.common` holds the shared options and the design
resolution. Every error a user can cause (a bad design file, a bad value, an impossible request)
ends as one line on stderr and exit status 2. Heavy modules are imported by the commands that
need them, so ``magfin --help`` stays quick.
"""

from __future__ import annotations

import sys
import warnings

from magfin.cli import blas_threads  # noqa: F401  (first: before numpy loads OpenBLAS)

# isort: split
import click

from magfin.cli import (
    analysis_cmds,
    control_cmds,
    dynamics_cmds,
    explore_cmds,
    firmware_cmds,
    fluid_cmds,
    hardware_cmds,
    optimize_cmds,
    paper_cmds,
    tolerance_cmds,
)
from magfin.cli.common import FLAGS
from magfin.cli.params import StrictGroup
from magfin.core.errors import MagfinError
from magfin.core.version import __version__


@click.group(cls=StrictGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(version=__version__, prog_name="magfin")
def cli() -> None:
    """magfin: design magneto-mechanical fin actuators (SI units inside; mm and Hz in tables)."""



def _out_of_range(exc: BaseException) -> MagfinError:
    return MagfinError("inputs", " ".join(sys.argv[1:]) or "the given values",
                       "values whose computation stays within floating-point range "
                       f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})")


def main(argv: list[str] | None = None) -> None:
    """Entry point: run the CLI, turning every user error into one line and exit status 2.

    Parameters
    ----------
    argv : list of str or None
        The arguments after ``magfin``; None: ``sys.argv[1:]``.
    """
    try:
        with warnings.catch_warnings():
            # a numerical warning (overflow, division by zero) means the inputs took the
            # computation out of floating-point range: a refused input, never a leaked warning
            warnings.simplefilter("error", RuntimeWarning)
            cli.main(args=argv, prog_name="magfin", standalone_mode=False)
    except RuntimeWarning as exc:
        click.echo(f"magfin: error: {_out_of_range(exc)}", err=True)
        sys.exit(2)
    except (OverflowError, ZeroDivisionError, FloatingPointError) as exc:
        click.echo(f"magfin: error: {_out_of_range(exc)}", err=True)
        sys.exit(2)
    except RecursionError:
        click.echo("magfin: error: input nested too deeply to read", err=True)
        sys.exit(2)
    except MemoryError:
        click.echo("magfin: error: the request needs more memory than this machine has; "
                   "ask for fewer samples, points or a shorter run (see docs/limits.md)",
                   err=True)
        sys.exit(2)
    except MagfinError as exc:
        click.echo(f"magfin: error: {exc.renamed(FLAGS)}", err=True)
        sys.exit(2)
    except click.exceptions.Abort:
        click.echo("magfin: aborted", err=True)
        sys.exit(130)
    except click.UsageError as exc:
        msg = exc.format_message().replace("\n", " ")
        where = exc.ctx.command_path if exc.ctx else "magfin"
        click.echo(f"magfin: error: {msg} (see '{where} --help')", err=True)
        sys.exit(2)
    except click.ClickException as exc:
        click.echo(f"magfin: error: {exc.format_message()}", err=True)
        sys.exit(2)
    except OSError as exc:
        click.echo(f"magfin: error: {exc}", err=True)
        sys.exit(2)
    sys.exit(0)


for _cmd in (
    analysis_cmds.params, analysis_cmds.equilibria, analysis_cmds.simulate_cmd,
    analysis_cmds.backbone_cmd, paper_cmds.figure, paper_cmds.reproduce, control_cmds.control,
    control_cmds.solenoid, dynamics_cmds.continuation_cmd, dynamics_cmds.stability_map_cmd,
    dynamics_cmds.response_cmd, dynamics_cmds.sweep_cmd, explore_cmds.explore,
    fluid_cmds.fluid_cmd, analysis_cmds.forces_cmd, hardware_cmds.coil,
    control_cmds.compare_controllers_cmd, optimize_cmds.optimize_cmd,
    tolerance_cmds.tolerance_cmd,
):
    cli.add_command(_cmd)
cli.add_command(firmware_cmds.export_controller)
