"""The outcome of one compliance check, shared by every group of the gate."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class CheckResult:
    """One gate check: its name, whether it passed, and the evidence (one line per finding)."""

    name: str
    passed: bool
    details: list[str] = field(default_factory=list)
    applicable: bool = True  # False: the check does not apply to this FMU; reported as N/A, never PASS

    @property
    def verdict(self) -> str:
        return "N/A" if not self.applicable else ("PASS" if self.passed else "FAIL")

    def line(self) -> str:
        return f"[{self.verdict}] {self.name}"
