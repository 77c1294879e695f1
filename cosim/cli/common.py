"""What several commands share: exit codes, finding a named scenario, the progress bar,
and the body of every export command. The library is imported inside the functions, so
that ``nfad --help`` stays fast."""
from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Optional

EXIT_OK, EXIT_COMPARE_FAILED, EXIT_BAD_INPUT, EXIT_RUN_FAILED, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
EXIT_BROKEN_PIPE = 128 + 13  # as a shell reports SIGPIPE


# where `nfad` finds named scenarios and the FMUs when it is not told (README "Run from any folder")
SCENARIOS_VAR, FMUS_VAR = "NFAD_SCENARIOS", "NFAD_FMUS"
PROJECT = Path(__file__).resolve().parents[2]  # the installed project (an editable install: the checkout)


def scenario_folders(given: Optional[Path] = None) -> list:
    """The folders searched for named scenarios, in order: ``--scenarios`` alone if given; else
    ./scenarios, every folder of $NFAD_SCENARIOS (os.pathsep-separated), the installed project's."""
    if given is not None:
        return [Path(given)]
    folders = [Path.cwd() / "scenarios"]
    folders += [Path(f) for f in os.environ.get(SCENARIOS_VAR, "").split(os.pathsep) if f]
    folders.append(PROJECT / "scenarios")
    unique = []
    for folder in folders:
        if all(folder.resolve() != u.resolve() for u in unique):
            unique.append(folder)
    return unique


def scenario_path(text: str, folders, suffix: str = ".toml", sub: str = "", what: str = "scenario") -> Path:
    """``text`` if it is a file or folder, else ``<folder>/<sub>/<text><suffix>`` in the first
    folder that has it; a ScenarioError saying where it looked (and the close names) if none."""
    from ..core.model_description import close_names
    from ..errors import ScenarioError
    folders = [folders] if isinstance(folders, Path) else list(folders)
    path = Path(text)
    if path.exists():
        return path
    for folder in folders:
        named = folder / sub / f"{text}{suffix}"
        if named.is_file():
            return named
    looked = ", ".join(str(folder / sub) for folder in folders)
    if path.suffix or len(path.parts) > 1:
        raise ScenarioError(f"{text}: no such {what} file (nor a {what} of that name in {looked})")
    names = sorted({p.stem for folder in folders for p in (folder / sub).glob(f"*{suffix}")})
    close = close_names(text, names)
    hint = f"; did you mean {' or '.join(close)}?" if close else (
        f"; there: {', '.join(names)}" if 0 < len(names) <= 15 else "; `nfad list` shows them" if names
        else f"; none there (give --scenarios or set {SCENARIOS_VAR})")
    raise ScenarioError(f"no {what} {text!r}: not a file, and not in {looked}{hint}")


def fmus_folder(given: Optional[Path], scenario_folder: Path) -> Path:
    """The folder {fmus} refers to: ``--fmus``, else $NFAD_FMUS, else fmus/ beside the scenario's
    folder if it exists, else the installed project's fmus/."""
    if given is not None:
        return Path(given).resolve()
    if os.environ.get(FMUS_VAR):
        return Path(os.environ[FMUS_VAR]).resolve()
    beside = scenario_folder.parent / "fmus"
    return beside if beside.is_dir() or not (PROJECT / "fmus").is_dir() else PROJECT / "fmus"


FMU_HINT = (f"the FMU files are built by `python build_fmus.py` in the project folder ({PROJECT}); "
            f"give another folder with --fmus or {FMUS_VAR}")


def progress_bar(total_ticks: int, quiet: bool, desc: str = "simulating"):
    """(update(tick, total) or None, close()): a tqdm bar on a terminal, nothing otherwise.
    One bar on line 0 that clears itself (leave=False, position=0): the next line printed
    starts at the left margin of a clean line (several bars open at once, each on its own
    line, left the cursor below the last one's line)."""
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm
    bar = tqdm(total=total_ticks, unit="step", desc=desc, leave=False, position=0, mininterval=0.5,
               dynamic_ncols=True)

    def update(tick, total):
        bar.update(tick - bar.n)
    return update, bar.close


def add_export_arguments(p, root: Path, out_help: str) -> None:
    """The arguments every scenario export command takes."""
    p.add_argument("scenario", help="a scenario file, or the name of one in --scenarios")
    p.add_argument("--variant", default=None, help="export this variant of a study")
    p.add_argument("--out", type=Path, default=None, help=out_help)
    p.add_argument("--fmus", type=Path, default=None, help="folder that {fmus} refers to")
    p.add_argument("--scenarios", type=Path, default=None, help=SCENARIOS_HELP)


SCENARIOS_HELP = (f"where named scenarios are (default: ./scenarios, then ${SCENARIOS_VAR}, then the "
                  f"installed project's scenarios/)")


def run_export(args, write, default_out: str, hint=None) -> int:
    """The body of every export command: the scenario named by ``args.scenario`` (or its
    variant ``args.variant``), the FMU folder, ``write(scenario, fmus, out) ->
    (written, skipped)``, and the report. Bad input raises (``main`` makes it exit 2)."""
    from ..core.scenario import load
    from ..errors import ScenarioError
    scenario = load(scenario_path(args.scenario, scenario_folders(args.scenarios)))
    if getattr(args, "variant", None) is not None:
        labels = [v.label for v in scenario.variants]
        if args.variant not in labels:
            raise ScenarioError(f"{scenario.source}: no variant {args.variant!r} (variants: {labels})")
        scenario = scenario.with_variant(scenario.variants[labels.index(args.variant)])
    fmus = fmus_folder(args.fmus, scenario.folder())
    written, skipped = write(scenario, fmus, args.out or Path(default_out.format(name=scenario.name)))
    print(f"wrote {written}" + (f" ({hint(written)})" if hint else ""))
    for item in skipped:
        print(f"  not exported: {item}")
    return EXIT_OK


# --- a results folder holds one run's files ----------------------------------------------
# A run into a folder that an earlier run wrote leaves only its own files. The earlier run's
# manifest (MANIFEST: each file it wrote and its sha256) says which files nfad wrote; before
# the run those still unchanged are moved aside (into ASIDE), after it they are deleted, or
# put back if the run wrote nothing (refused before it started: an FMU refusing a start value
# at initialization, which nothing could check before). A file no manifest lists (the user's
# notes, a file from before manifests) and a listed file changed since are never touched.
# The folder keeps stable paths (results/<scenario>/<scenario>.csv), which a fresh folder per
# run would not give scripts and the docs.
MANIFEST = "nfad-manifest.json"
ASIDE = ".nfad-previous-run"


def folder_state(folder: Path) -> dict:
    """{path relative to ``folder``: (mtime_ns, size, inode)} of every regular file under it
    (symbolic links not followed; the manifest and set-aside files left out)."""
    state = {}
    folder = Path(folder)
    if not folder.is_dir():
        return state
    for root, dirs, files in os.walk(folder):
        dirs[:] = [d for d in dirs if not (Path(root) == folder and d.startswith(ASIDE))]
        for name in files:
            path = Path(root) / name
            st = path.lstat()
            if path.is_symlink() or not path.is_file():
                continue
            rel = path.relative_to(folder).as_posix()
            if rel != MANIFEST:
                state[rel] = (st.st_mtime_ns, st.st_size, st.st_ino)
    return state


def _sha256(path: Path) -> str:
    from ..core.model_description import sha256_of  # lazy: `nfad --help` stays light
    return sha256_of(path)


def _previous_files(folder: Path) -> dict:
    """{relative path: sha256} that the folder's manifest lists (paths inside the folder only)."""
    import json
    try:
        files = json.loads((folder / MANIFEST).read_text()).get("files", {})
    except (OSError, ValueError, AttributeError):
        return {}
    if not isinstance(files, dict):
        return {}
    return {rel: digest for rel, digest in files.items()
            if isinstance(rel, str) and isinstance(digest, str) and rel and not Path(rel).is_absolute()
            and ".." not in Path(rel).parts and rel != MANIFEST and not rel.startswith(ASIDE)}


class ResultsFolder:
    """``start()`` before a run into ``folder``, ``finish()`` after it (whatever its end):
    the folder then holds this run's files and the user's (see the comment above)."""

    def __init__(self, folder: Path, command: str):
        self.folder, self.command = Path(folder), command
        self.before: dict = {}
        self.moved: list = []   # files of the earlier run set aside
        self.kept: list = []    # files of the earlier run changed since: left alone
        self.aside: Optional[Path] = None

    def start(self) -> None:
        self.before = folder_state(self.folder)
        for rel, digest in sorted(_previous_files(self.folder).items()):
            path = self.folder / rel
            if path.is_symlink() or not path.is_file():
                continue
            if _sha256(path) != digest:
                self.kept.append(rel)
                continue
            if self.aside is None:
                self.aside = self.folder / f"{ASIDE}-{os.getpid()}"
                self.aside.mkdir()
            (self.aside / rel).parent.mkdir(parents=True, exist_ok=True)
            path.rename(self.aside / rel)
            self.moved.append(rel)

    def finish(self) -> tuple[list, list]:
        """(removed, kept): the earlier run's files this run did not write again (deleted),
        and those changed since (left in place). Nothing removed if the run wrote nothing."""
        import json
        import shutil
        written = sorted(rel for rel, state in folder_state(self.folder).items() if self.before.get(rel) != state)
        if not written:  # refused before it started: the earlier run's files go back
            for rel in self.moved:
                (self.folder / rel).parent.mkdir(parents=True, exist_ok=True)
                (self.aside / rel).rename(self.folder / rel)
            if self.aside is not None:
                shutil.rmtree(self.aside)
            return [], []
        if self.aside is not None:
            shutil.rmtree(self.aside)  # holds only the files start() moved there
        removed = [rel for rel in self.moved if rel not in written]
        for rel in removed:  # a case folder an earlier study wrote, now empty, goes too
            parent = (self.folder / rel).parent
            while parent != self.folder and parent.is_dir() and not any(parent.iterdir()):
                parent.rmdir()
                parent = parent.parent
        manifest = {"written_by": self.command, "files": {rel: _sha256(self.folder / rel) for rel in written}}
        (self.folder / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")
        return removed, self.kept


def results_folder_notes(removed: list, kept: list) -> list:
    """What ``ResultsFolder.finish`` did, in a line or two (nothing if it did nothing)."""
    def names(items):
        return ", ".join(items[:5]) + (f" and {len(items) - 5} more" if len(items) > 5 else "")
    lines = []
    if removed:
        lines.append(f"removed {len(removed)} file(s) an earlier run wrote and this one did not: {names(removed)}")
    if kept:
        lines.append(f"kept {len(kept)} file(s) an earlier run wrote that were changed since: {names(kept)}")
    return lines
