"""The state of a report while it runs: what it has computed and written so far."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from magfin.design import Design
from magfin.dynamics.equilibria import EquilibriumAnalysis
from magfin.io.writers import write_file
from magfin.paper.document import Block
from magfin.paper.tables import Assumption, rows_to_csv, to_json
from magfin.physics.model import Model


@dataclass
class RunState:
    """What a reproduction has computed and written so far (mutable while it runs).

    Parameters
    ----------
    design, model, analysis : Design, Model, EquilibriumAnalysis
        The design, its model, and the fixed points of the undamped model.
    folder : Path
        The temporary folder being written.
    files : dict of str to str
        File name -> what it holds.
    figures : dict of str to str or None
        Figure name -> None if drawn, else why not.
    notices : list of str
        Plain statements the report opens with.
    sections : dict of str to list of Block
        Report blocks by section name.
    assumptions : list of Assumption
        Values the paper leaves open, with magfin's choice.
    turns : dict of float to float or None
        Turns per coil by damping ratio (the paper's method), once the coils are sized.
    winding_turns : dict of float to (float, float) or None
        Turns per coil of magfin's real winding by damping ratio, (with the start-up, steady
        orbit alone), once the coils are sized.
    amplitude_problem : str or None
        Why the reference amplitude cannot be tracked on this design, or None.
    figure_notes : dict of str to str
        What a figure does differently on this design (e.g. adapted amplitudes), by name.
    timings : dict of str to float
        Seconds per step (wall, s).
    cpu_timings : dict of str to float
        CPU-seconds per step in this process (s).
    worker_timings : dict of str to (float, float)
        For the steps the second process computed: its CPU-seconds and wall time (s).
    taken_back : dict of str to (float, float)
        For the second process's steps this one computed instead (taken back from its queue):
        their CPU-seconds and wall time here (s).
    reproduction : bool
        Whether the design is the paper's (a reproduction) or another (a design report).
    figure_says : dict of str to str
        What each drawn figure shows for this design, in a sentence, by name.
    """

    design: Design
    model: Model
    analysis: EquilibriumAnalysis
    folder: Path
    files: dict[str, str] = field(default_factory=dict)
    figures: dict[str, str | None] = field(default_factory=dict)
    notices: list[str] = field(default_factory=list)
    sections: dict[str, list[Block]] = field(default_factory=dict)
    assumptions: list[Assumption] = field(default_factory=list)
    turns: dict[float, float] | None = None
    winding_turns: dict[float, tuple[float, float]] | None = None
    amplitude_problem: str | None = None
    figure_notes: dict[str, str] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    cpu_timings: dict[str, float] = field(default_factory=dict)
    worker_timings: dict[str, tuple[float, float]] = field(default_factory=dict)
    taken_back: dict[str, tuple[float, float]] = field(default_factory=dict)
    reproduction: bool = True
    figure_says: dict[str, str] = field(default_factory=dict)

    def write(self, name: str, text: str, what: str) -> None:
        """Write ``text`` to ``name`` in the folder and record what it is.

        Parameters
        ----------
        name : str
            File name in the folder.
        text : str
            Its content.
        what : str
            What it is, for the report's file list.
        """
        write_file(self.folder / name, text, option="--out", force=True)
        self.files[name] = what

    def table(self, stem: str, rows: list[dict[str, Any]], what: str) -> None:
        """Write ``stem.csv`` and ``stem.json`` (a list of row objects).

        Parameters
        ----------
        stem : str
            File stem.
        rows : list of dict of str to Any
            The rows.
        what : str
            What they are, for the report's file list.
        """
        self.write(f"{stem}.csv", rows_to_csv(rows), what + " (CSV)")
        self.write(f"{stem}.json", to_json(rows), what + " (JSON)")
