#!/usr/bin/env python3
"""Build the project's FMUs into fmus/ with pythonfmu, then complete and check them.

For each FMU:
1. bundle the ``components`` package under a per-FMU, content-hashed name
   (``nfad_<fmu>_<hash>``), so that FMUs never share modules in the one interpreter
   all pythonfmu FMUs of a process share (fmi-pitfalls item 1), and write that name
   into the slave script;
2. write the FMU's Python requirements to resources/requirements.txt;
3. build with pythonfmu (FMU state get/set and serialisation enabled); the
   modelDescription is completed by components/fmi/model_description.py;
4. replace the linux64 binary by the status shim (fmi_shim/), which forwards to the
   pythonfmu binary and maps logged errors to fmi2Error;
5. validate with fmpy.validation.validate_fmu: any problem fails the build;
6. documentation/index.html: variables, units and equations (tools/fmu_documentation.py).

It also compiles the two third-party C FMUs of tests/thirdparty/ (a linear Nomoto ship
and a plain PID autopilot, in degrees, not built with pythonfmu) into fmus/thirdparty/,
for the `swap` scenario.

Usage: python build_fmus.py [--out fmus] [--only ShipPlant ...] [--no-thirdparty]
"""
from __future__ import annotations

import argparse
import hashlib
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent
COMPONENTS = ROOT / "components"


@dataclass(frozen=True)
class FmuSpec:
    name: str  # FMU and class name (modelIdentifier)
    script: str  # slave script in components/, a unique module name
    requirements: tuple[str, ...]


# pythonfmu bundles itself into resources/, so it is not a requirement of the host
COMMON = ("numpy>=1.24",)
FMUS = (
    FmuSpec("ShipPlant", "ship_plant_fmu.py", COMMON),
    FmuSpec("Disturbances", "disturbances_fmu.py", COMMON + ("scipy>=1.10",)),
    FmuSpec("NfadAutopilot", "nfad_autopilot_fmu.py",
            COMMON + ("scipy>=1.10", "networkx>=3.0", "scikit-fuzzy==0.5.0")),
    FmuSpec("ShipManeuvering", "ship_maneuvering_fmu.py", COMMON),
)


class BuildError(RuntimeError):
    pass


def _library_files() -> list[Path]:
    return sorted(p for p in COMPONENTS.rglob("*.py") if "__pycache__" not in p.parts)


def library_name(fmu_name: str) -> str:
    """``nfad_<fmu>_<content hash>``: same FMU from the same sources -> same bundled name.

    Each FMU gets its own copy: a package shared by several FMUs would keep the
    ``__path__`` of whichever FMU was extracted first, and break when the host deletes
    that extraction folder before the next instantiation (measured with fmpy).
    """
    digest = hashlib.sha256()
    for path in _library_files():
        digest.update(str(path.relative_to(COMPONENTS)).encode())
        digest.update(path.read_bytes())
    return f"nfad_{fmu_name.lower()}_{digest.hexdigest()[:12]}"


def _stage(spec: FmuSpec, stage: Path, library: str) -> Path:
    shutil.copytree(COMPONENTS, stage / library,
                    ignore=shutil.ignore_patterns("__pycache__", *(s.script for s in FMUS)))
    source = (COMPONENTS / spec.script).read_text()
    placeholder = 'LIBRARY = "components"'
    if placeholder not in source:
        raise BuildError(f"{spec.script}: the line {placeholder!r} is missing")
    script = stage / spec.script
    script.write_text(source.replace(placeholder, f'LIBRARY = "{library}"'))
    (stage / "requirements.txt").write_text("\n".join(spec.requirements) + "\n")
    return script


def _description(spec: FmuSpec) -> str:
    text = (COMPONENTS / spec.script).read_text()
    start = text.index("description = (") + len("description = (")
    joined = "".join(part.strip().strip('"') for part in text[start:text.index(")\n", start)].split("\n"))
    return " ".join(joined.split())


def build_one(spec: FmuSpec, out_dir: Path, shim: Path | None) -> Path:
    from pythonfmu import FmuBuilder

    library = library_name(spec.name)
    with tempfile.TemporaryDirectory(prefix=f"build_{spec.name}_") as tmp:
        stage = Path(tmp) / "stage"
        stage.mkdir()
        script = _stage(spec, stage, library)
        from tools.fmu_documentation import write as write_documentation
        documentation = write_documentation(spec.name, _description(spec), Path(tmp) / "documentation").parent
        sys.path.insert(0, str(stage))
        try:
            fmu = FmuBuilder.build_FMU(
                script, dest=Path(tmp),
                project_files=[stage / library, stage / "requirements.txt"],
                documentation_folder=documentation,
                canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        finally:
            sys.path.remove(str(stage))
            for name in [m for m in sys.modules if m == library or m.startswith(library + ".")
                         or m == Path(spec.script).stem]:
                del sys.modules[name]
        if fmu.stem != spec.name:
            raise BuildError(f"{spec.script} built {fmu.name}, expected {spec.name}.fmu")
        if shim is not None:
            from fmi_shim.install import install_shim
            install_shim(fmu, shim)
        target = out_dir / f"{spec.name}.fmu"
        shutil.move(str(fmu), target)
    return target


def validate(fmu: Path) -> list[str]:
    from fmpy.validation import validate_fmu
    return list(validate_fmu(str(fmu)))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "fmus", help="output folder (default: fmus/)")
    parser.add_argument("--only", nargs="*", default=None, help="build only these FMUs")
    parser.add_argument("--no-thirdparty", action="store_true",
                        help="do not build the third-party C FMUs into <out>/thirdparty")
    parser.add_argument("--no-shim", action="store_true",
                        help="keep pythonfmu's plain binary (errors then reach the host as OK or Fatal)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    selected = [s for s in FMUS if args.only is None or s.name in args.only]
    unknown = set(args.only or ()) - {s.name for s in FMUS}
    if unknown:
        parser.error(f"unknown FMU(s) {sorted(unknown)}; known: {[s.name for s in FMUS]}")
    sys.path.insert(0, str(ROOT))
    shim = None
    with tempfile.TemporaryDirectory(prefix="nfad_shim_") as tmp:
        if not args.no_shim:
            from fmi_shim.install import compile_shim
            shim = compile_shim(Path(tmp) / "status_shim.so")
        failed = False
        for spec in selected:
            fmu = build_one(spec, args.out, shim)
            problems = validate(fmu)
            if problems:
                failed = True
                print(f"{fmu}: fmpy validation found {len(problems)} problem(s):")
                for problem in problems:
                    print("   ", problem)
            else:
                print(f"{fmu}: built, fmpy validation passed")
    if not args.no_thirdparty and args.only is None:
        from tests.thirdparty.build import build_c_fmu
        for source in sorted((ROOT / "tests" / "thirdparty").iterdir()):
            if (source / "modelDescription.xml").is_file():
                fmu = build_c_fmu(source, args.out / "thirdparty")
                problems = validate(fmu)
                failed |= bool(problems)
                print(f"{fmu}: built (C, third party), fmpy validation "
                      f"{'passed' if not problems else 'found: ' + '; '.join(problems)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
