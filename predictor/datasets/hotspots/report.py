"""The report of an import: what was imported, and every entry that was not."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["REPORT_FILE", "ImportReport"]

REPORT_FILE = "import_report.json"


@dataclass(frozen=True)
class ImportReport:
    """What an import did, and every entry it did not import (never dropped silently).

    Attributes:
        out: the data set folder written.
        imported: ``{"train_clips": n, "test_clips": n, "train_images": n, "test_images": n}``.
        with_trajectory: samples that got a demonstration, by the same keys.
        no_motion: entries whose (verb, noun) has no Table I motion: dicts with ``entry``
            (e.g. ``"train_clips[4]"``), ``verb``, ``noun``.
        missing_frames: clips with missing frame files: ``entry`` and ``frames`` (paths).
        no_demonstration: motion -> number of samples stored without a trajectory because no
            demonstration of that motion was given.
        unreadable: entries skipped because an image or crop could not be read (``entry``,
            ``reason``).
        no_object: region images without a noun (``entry``).
        no_inactive_image: clips stored without a positive image (their noun has no inactive
            image): ``entry``, ``noun``.
        demonstrations: demonstrations available per motion.
    """

    out: str
    imported: dict[str, int]
    with_trajectory: dict[str, int]
    no_motion: list[dict[str, Any]] = field(default_factory=list)
    missing_frames: list[dict[str, Any]] = field(default_factory=list)
    no_demonstration: dict[str, int] = field(default_factory=dict)
    unreadable: list[dict[str, Any]] = field(default_factory=list)
    no_object: list[dict[str, Any]] = field(default_factory=list)
    no_inactive_image: list[dict[str, Any]] = field(default_factory=list)
    demonstrations: dict[str, int] = field(default_factory=dict)

    @property
    def total(self) -> int:
        """Samples written."""
        return int(sum(self.imported.values()))

    def counts(self) -> dict[str, int]:
        """The summary counts (what ``irmt data import`` prints)."""
        return {
            "imported": self.total,
            "with_trajectory": int(sum(self.with_trajectory.values())),
            "no_motion": len(self.no_motion),
            "missing_frames": len(self.missing_frames),
            "no_demonstration": int(sum(self.no_demonstration.values())),
            "unreadable": len(self.unreadable),
            "no_object": len(self.no_object),
            "no_inactive_image": len(self.no_inactive_image),
        }

    def to_json(self) -> dict[str, Any]:
        """JSON-able dict (what ``import_report.json`` holds)."""
        return {
            "schema": "irmt.import-report/1",
            "out": self.out,
            "counts": self.counts(),
            "imported": self.imported,
            "with_trajectory": self.with_trajectory,
            "no_motion": self.no_motion,
            "missing_frames": self.missing_frames,
            "no_demonstration": self.no_demonstration,
            "unreadable": self.unreadable,
            "no_object": self.no_object,
            "no_inactive_image": self.no_inactive_image,
            "demonstrations": self.demonstrations,
        }
