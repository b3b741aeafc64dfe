"""One row of the paper-vs-ours table (``bumpsim compare``): a statement, the paper's value,
ours, the tolerance and the verdict. Shared by :mod:`.comparison` (SPEC §6) and :mod:`.incline`
(SPEC §9)."""
from __future__ import annotations


class Check:
    """One row of the paper-vs-ours table."""

    def __init__(self, id, figure, statement, paper, tolerance):
        self.id, self.figure, self.statement = id, figure, statement
        self.paper, self.tolerance = paper, tolerance
        self.ours, self.passed, self.note = "not run", None, ""

    def set(self, ours, passed, note=""):
        self.ours, self.passed, self.note = ours, bool(passed), note
        return self

    def row(self) -> dict:
        verdict = {True: "pass", False: "FAIL", None: "not run"}[self.passed]
        return {"id": self.id, "figure": self.figure, "statement": self.statement,
                "paper": self.paper, "ours": self.ours, "tolerance": self.tolerance,
                "result": verdict, "note": self.note}
