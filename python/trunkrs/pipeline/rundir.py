"""The run folder: one artefact file per step and a manifest (``run.json``) of completed steps.

A step counts as complete when the manifest lists it as done **and** every artefact it names
exists. The manifest is rewritten atomically (temporary file in the same folder, then rename)
after each step, so a run killed at any moment leaves a consistent manifest: ``--resume`` continues
with the first step that is not complete and re-runs every step after it."""

from __future__ import annotations

import json
from pathlib import Path, PurePosixPath
from typing import Any

from trunkrs.errors import OutputPathError
from trunkrs.outputs import atomic_path, check_writable, read_text_input, write_text
from trunkrs.pipeline.errors import PipelineError

MANIFEST = "run.json"
FORMAT = "trunkrs-run-1"


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename
    (:func:`trunkrs.outputs.write_text`: random name, O_EXCL, the mode of any other output)."""
    write_text(path, text)


def check_writable_dir(path: Path) -> None:
    """Create ``path`` if needed and prove that a file can be written in it."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise PipelineError(f"run folder {str(path)!r} is not writable: {exc}") from None
    try:
        check_writable(path / MANIFEST, "run folder")
    except OutputPathError as exc:
        raise PipelineError(str(exc)) from None


def artefact_name(name: object) -> str:
    """``name`` if it is a relative path that stays inside the run folder (``track.csv``,
    ``calib/board_0.png``); a manifest entry such as ``../x.toml`` or ``/dev/zero`` is refused,
    so a run folder is only ever read from inside."""
    parts = PurePosixPath(name).parts if isinstance(name, str) else ()
    if (
        not isinstance(name, str)
        or not parts
        or name.startswith("/")
        or "\\" in name
        or "\0" in name
        or any(part in ("..", ".") for part in parts)
    ):
        raise PipelineError(f"{MANIFEST}: artefact {name!r} is not a path inside the run folder")
    return name


class RunFolder:
    """A run folder and its manifest."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)
        self.manifest_path = self.root / MANIFEST
        self.data: dict[str, Any] = {"format": FORMAT, "settings": {}, "steps": {}}

    def path(self, name: str) -> Path:
        """Path of an artefact inside the folder (``name`` must be a plain file name)."""
        return self.root / artefact_name(name)

    # ------------------------------------------------------------------------ manifest i/o
    @classmethod
    def create(cls, root: str | Path, settings: dict[str, Any], *, resume: bool) -> RunFolder:
        """Open a run folder for a pick-up. Without ``resume`` the folder must not hold a run yet;
        with it, an existing manifest is read (and must exist) and its settings win."""
        run = cls(root)
        check_writable_dir(run.root)
        if run.manifest_path.exists():
            if not resume:
                raise PipelineError(
                    f"run folder {str(run.root)!r} already holds a run ({MANIFEST}); "
                    "use --resume to continue it or choose a new --out"
                )
            run.load()
        else:
            if resume:
                raise PipelineError(f"--resume: {str(run.manifest_path)!r} does not exist")
            run.data["settings"] = json.loads(json.dumps(settings))  # as a resumed run sees it
            run.save()
        return run

    @classmethod
    def open(cls, root: str | Path) -> RunFolder:
        """Open an existing run folder (for ``report`` and ``identify``)."""
        run = cls(root)
        if not run.manifest_path.is_file():
            raise PipelineError(f"{str(run.root)!r} is not a run folder: {MANIFEST} is missing")
        run.load()
        return run

    def load(self) -> None:
        """Read the manifest."""
        text = read_text_input(self.manifest_path, "run manifest", PipelineError)
        try:
            data = json.loads(text)
        except ValueError as exc:
            raise PipelineError(f"cannot read {str(self.manifest_path)!r}: {exc}") from None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise PipelineError(f"{str(self.manifest_path)!r} is not a trunkrs run manifest")
        data.setdefault("settings", {})
        data.setdefault("steps", {})
        bad = None
        if not isinstance(data["settings"], dict):
            bad = f"'settings' is {type(data['settings']).__name__}, not an object"
        elif not isinstance(data["steps"], dict):
            bad = f"'steps' is {type(data['steps']).__name__}, not an object"
        else:
            for name, rec in data["steps"].items():
                if rec is not None and not isinstance(rec, dict):
                    bad = f"step {name!r} is {type(rec).__name__}, not an object"
                elif rec and not isinstance(rec.get("seconds", 0.0), (int, float)):
                    bad = f"step {name!r}: 'seconds' is not a number"
                elif rec and not isinstance(rec.get("artefacts", []), list):
                    bad = f"step {name!r}: 'artefacts' is not a list"
                elif rec and any(not isinstance(a, str) for a in rec.get("artefacts", [])):
                    bad = f"step {name!r}: an artefact name is not a string"
                if bad:
                    break
        if bad:
            raise PipelineError(f"{str(self.manifest_path)!r} is malformed: {bad}")
        self.data = data

    def save(self) -> None:
        """Rewrite the manifest atomically."""
        atomic_write_text(self.manifest_path, json.dumps(self.data, indent=2) + "\n")

    # ------------------------------------------------------------------------------ steps
    @property
    def settings(self) -> dict[str, Any]:
        """The settings the run was started with."""
        return self.data["settings"]

    def is_complete(self, step: str) -> bool:
        """True if ``step`` is recorded as done and all its artefacts exist."""
        rec = self.data["steps"].get(step)
        if not rec or not rec.get("done"):
            return False
        return all(self.path(a).exists() for a in rec.get("artefacts", []))

    def mark_done(self, step: str, artefacts: list[str], seconds: float, **info: Any) -> None:
        """Record ``step`` as complete with its artefacts, wall time (s) and extra facts."""
        self.data["steps"][step] = {
            "done": True,
            "artefacts": artefacts,
            "seconds": round(float(seconds), 3),
            **info,
        }
        self.save()

    def mark_failed(self, step: str, error: str, seconds: float, **info: Any) -> None:
        """Record that ``step`` failed, with extra facts (e.g. what the drive did); the artefacts
        of earlier steps stay."""
        self.data["steps"][step] = {
            "done": False,
            "error": error,
            "seconds": round(seconds, 3),
            **info,
        }
        self.save()

    def invalidate(self, step: str) -> None:
        """Forget ``step`` (it will run again)."""
        if self.data["steps"].pop(step, None) is not None:
            self.save()

    def step_info(self, step: str) -> dict[str, Any]:
        """The manifest record of ``step`` (empty if none)."""
        return dict(self.data["steps"].get(step) or {})


__all__ = [
    "MANIFEST",
    "RunFolder",
    "atomic_path",
    "atomic_write_text",
    "artefact_name",
    "check_writable_dir",
]
