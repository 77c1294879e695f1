#!/usr/bin/env python3
"""Build the project's FMUs into fmus/ with pythonfmu, then complete and check them.

For each FMU:
1. bundle the ``components`` package under a per-FMU, content-hashed name
   (``nfad_<fmu>_<hash>``), so that FMUs never share modules in the one interpreter
   all pythonfmu FMUs of a process share (fmi-pitfalls item 1), and write that name
   into the slave script;
2. bundle the pure-Python packages the FMU needs (scikit-fuzzy, packaging) into
   resources/site, used when the Python running the FMU has none of its own; write
   what a host machine must provide to resources/requirements.txt (pip),
   resources/requirements.json (machine-readable) and resources/README.md, and into
   the FMU's documentation;
3. build with pythonfmu (FMU state get/set and serialisation enabled); the
   modelDescription is completed by components/fmi/model_description.py;
4. replace the linux64 and win64 binaries by the shim (fmi_shim/), which forwards to
   pythonfmu's binary, finds Python by itself in C hosts, and maps logged errors to
   fmi2Error (win64 only when mingw-w64 is installed);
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
import importlib.metadata
import importlib.util
import json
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
    requirements: tuple[str, ...]  # binary packages the host machine's Python must have
    bundled: tuple[str, ...] = ()  # pure-Python distributions carried in resources/site


# What the host's Python must have: binary packages only (numpy; scipy where the models
# use scipy.linalg / scipy.special, and skfuzzy imports scipy). pythonfmu bundles its own
# Python part into resources/; the pure-Python packages below travel in resources/site.
# networkx is not needed: only skfuzzy.control uses it, and the FMU never imports that
# (it is the test reference of components/models/fuzzy_gains.py).
COMMON = ("numpy>=1.24",)
FMUS = (
    FmuSpec("ShipPlant", "ship_plant_fmu.py", COMMON),
    FmuSpec("Disturbances", "disturbances_fmu.py", COMMON + ("scipy>=1.10",)),
    FmuSpec("NfadAutopilot", "nfad_autopilot_fmu.py", COMMON + ("scipy>=1.10",),
            bundled=("scikit-fuzzy", "packaging")),
    FmuSpec("ShipManeuvering", "ship_maneuvering_fmu.py", COMMON),
)
DEBIAN_PACKAGE = {"numpy": "python3-numpy", "scipy": "python3-scipy"}
PY_MIN, PY_MAX = "3.11", "3.14"  # fmi_shim/status_shim.c SHIM_PY_MIN_MINOR / _MAX_MINOR
TESTED_PYTHONS = ("CPython 3.11.7 (pyenv, the build's)", "CPython 3.11.2 (Debian 12 python3)")

# appended to the bundled library's __init__.py: resources/site goes to the END of
# sys.path, so a host Python's own packages win (a host's modules are never shadowed
# by a copy in an extraction folder the host may delete later)
SITE_HOOK = """

# added by build_fmus.py: the pure-Python packages this FMU carries (resources/site),
# used when the Python running the FMU has none of its own
import os as _os
import sys as _sys

_site = _os.path.join(_os.path.dirname(_os.path.dirname(_os.path.abspath(__file__))), "site")
if _os.path.isdir(_site) and _site not in _sys.path:
    _sys.path.append(_site)
del _os, _sys, _site
"""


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


def _requirement_name(requirement: str) -> str:
    for sep in ("==", ">=", "<=", "~=", ">", "<", "!=", "[", ";", " "):
        requirement = requirement.split(sep)[0]
    return requirement.strip()


def _bundle(distribution: str, site: Path) -> dict:
    """Copy an installed pure-Python distribution (its packages and dist-info) into site/."""
    dist = importlib.metadata.distribution(distribution)
    tops = (dist.read_text("top_level.txt") or "").split()
    if not tops:  # no top_level.txt (flit, hatch): the folders holding an __init__.py
        tops = sorted({f.parts[0] for f in dist.files or () if len(f.parts) > 1
                       and f.parts[-1] == "__init__.py" and not f.parts[0].endswith(".dist-info")})
    for top in tops:
        spec = importlib.util.find_spec(top)
        if spec is None or not spec.submodule_search_locations:
            raise BuildError(f"cannot bundle {distribution}: its package {top} is not importable")
        source = Path(list(spec.submodule_search_locations)[0])
        if any(p.suffix in (".so", ".pyd") for p in source.rglob("*")):
            raise BuildError(f"cannot bundle {distribution}: it has compiled extensions")
        shutil.copytree(source, site / top, ignore=shutil.ignore_patterns("__pycache__", "tests"))
    info = Path(str(dist._path))  # the .dist-info folder: METADATA and licence for the user
    shutil.copytree(info, site / info.name,
                    ignore=shutil.ignore_patterns("RECORD", "INSTALLER", "direct_url.json", "REQUESTED"))
    return {"name": dist.metadata["Name"], "version": dist.version, "packages": tops,
            "license": dist.metadata.get("License") or dist.metadata.get("License-Expression") or ""}


def host_requirements(spec: FmuSpec, bundled: list[dict]) -> dict:
    """resources/requirements.json: what a machine must have to run this FMU."""
    packages = []
    for requirement in spec.requirements:
        name = _requirement_name(requirement)
        packages.append({"name": name, "requirement": requirement,
                         "debian": DEBIAN_PACKAGE.get(name, ""), "kind": "binary"})
    minor = PY_MIN.split(".")[1]
    debian = ["python3", f"libpython3.{minor}"] + [p["debian"] for p in packages if p["debian"]]
    return {
        "fmu": spec.name,
        "python": {"implementation": "CPython", "minimum": PY_MIN, "maximum": PY_MAX,
                   "tested": list(TESTED_PYTHONS),
                   "shared_library": "libpython3.X.so.1.0 of that Python, for C/C++ hosts "
                                     "(Debian: libpython3.X; source builds: --enable-shared)"},
        "host_packages": packages,
        "pip": f"pip install -r requirements.txt  ({' '.join(spec.requirements)})",
        "debian": "apt install " + " ".join(debian),
        "bundled": bundled + [{"name": "pythonfmu", "version": _version("pythonfmu"),
                               "packages": ["pythonfmu"], "license": "MIT"}],
        "not_needed": ["networkx (only skfuzzy.control uses it; the FMU does not)"]
        if "scikit-fuzzy" in spec.bundled else [],
        "python_search_order": [
            "a Python already in the host process (Python hosts: fmpy, ecospy, libcosimpy)",
            "NFAD_FMU_LIBPYTHON (a libpython path or soname)",
            "binaries/linux64/libpython.txt (optional, written at install time)",
            "PYTHONHOME/lib/libpython3.X.so.1.0",
            "each python3 on PATH, in order (a virtual environment counts with its packages)",
            "/usr/local/bin/python3, /usr/bin/python3",
            "libpython3.X.so.1.0 through the dynamic linker's search path, newest first"],
        "environment": "PYTHONHOME and PYTHONPATH, if set, are honoured by Python itself; "
                       "no variable is needed",
        "platforms": {"linux64": "tested (Python hosts, C hosts, another machine)",
                      "win64": "shim cross-compiled with mingw-w64 and tested under wine against "
                               "a stand-in of pythonfmu's DLL; never run with CPython on Windows"},
    }


def _version(distribution: str) -> str:
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return ""


def host_readme(req: dict) -> str:
    """resources/README.md: the same as requirements.json, for people."""
    lines = [f"# {req['fmu']}.fmu: what a host machine needs", "",
             f"- **CPython {req['python']['minimum']} to {req['python']['maximum']}** "
             f"(tested: {', '.join(req['python']['tested'])}).",
             f"- In a C/C++ FMI tool also its shared library: {req['python']['shared_library']}.",
             "- These packages in that Python (binary packages are not carried in the FMU):"]
    lines += [f"  - `{p['requirement']}`" + (f" (Debian/Ubuntu: `{p['debian']}`)" if p["debian"] else "")
              for p in req["host_packages"]]
    lines += ["", f"Debian/Ubuntu: `{req['debian']}`. Elsewhere: `{req['pip']}` in the Python the "
              "tool will use.", "",
              "Carried inside the FMU (nothing to install): " + ", ".join(
                  f"{b['name']} {b['version']}" for b in req["bundled"])
              + " (resources/site and resources/pythonfmu; a Python that has its own copy uses its own).", ""]
    if req["not_needed"]:
        lines += ["Not needed: " + "; ".join(req["not_needed"]) + ".", ""]
    lines += ["## How the FMU finds Python (no environment variable needed)", ""]
    lines += [f"{i}. {step}" for i, step in enumerate(req["python_search_order"], 1)]
    lines += ["", req["environment"] + ". If nothing fits, fmi2Instantiate returns NULL and logs, "
              "through the tool's logger, every candidate tried and what to install.", "",
              "## Platforms", ""]
    lines += [f"- {k}: {v}" for k, v in req["platforms"].items()]
    return "\n".join(lines) + "\n"


def _documentation_section(req: dict) -> str:
    import html
    items = "".join(f"<li><code>{html.escape(p['requirement'])}</code>"
                    + (f" (Debian: <code>{p['debian']}</code>)" if p["debian"] else "") + "</li>"
                    for p in req["host_packages"])
    return (f"<h2>What a host machine needs</h2><p>CPython {req['python']['minimum']} to "
            f"{req['python']['maximum']}; in a C/C++ tool its shared library "
            f"(libpython3.X.so.1.0). Packages:</p><ul>{items}</ul><p>Debian/Ubuntu: "
            f"<code>{html.escape(req['debian'])}</code>. Carried inside the FMU: "
            + html.escape(", ".join(f"{b['name']} {b['version']}" for b in req["bundled"]))
            + ". The FMU finds Python by itself (order and details: resources/README.md, "
            "machine-readable: resources/requirements.json).</p>")


def _stage(spec: FmuSpec, stage: Path, library: str) -> Path:
    shutil.copytree(COMPONENTS, stage / library,
                    ignore=shutil.ignore_patterns("__pycache__", *(s.script for s in FMUS)))
    bundled = []
    if spec.bundled:
        site = stage / "site"
        site.mkdir()
        bundled = [_bundle(d, site) for d in spec.bundled]
        init = stage / library / "__init__.py"
        init.write_text(init.read_text() + SITE_HOOK)
    req = host_requirements(spec, bundled)
    (stage / "requirements.json").write_text(json.dumps(req, indent=2) + "\n")
    (stage / "README.md").write_text(host_readme(req))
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


def build_one(spec: FmuSpec, out_dir: Path, shim: Path | None, shim_dll: Path | None = None) -> Path:
    from pythonfmu import FmuBuilder

    library = library_name(spec.name)
    with tempfile.TemporaryDirectory(prefix=f"build_{spec.name}_") as tmp:
        stage = Path(tmp) / "stage"
        stage.mkdir()
        script = _stage(spec, stage, library)
        from tools.fmu_documentation import write as write_documentation
        index = write_documentation(spec.name, _description(spec), Path(tmp) / "documentation")
        section = _documentation_section(json.loads((stage / "requirements.json").read_text()))
        index.write_text(index.read_text().replace("</body>", section + "</body>", 1))
        documentation = index.parent
        project_files = [stage / library, stage / "requirements.txt", stage / "requirements.json",
                         stage / "README.md"] + ([stage / "site"] if spec.bundled else [])
        sys.path.insert(0, str(stage))
        try:
            fmu = FmuBuilder.build_FMU(
                script, dest=Path(tmp),
                project_files=project_files,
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
            install_shim(fmu, shim, shim_dll_path=shim_dll)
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
    shim = shim_dll = None
    with tempfile.TemporaryDirectory(prefix="nfad_shim_") as tmp:
        if not args.no_shim:
            from fmi_shim.install import compile_shim, compile_shim_win64
            shim = compile_shim(Path(tmp) / "status_shim.so")
            shim_dll = compile_shim_win64(Path(tmp) / "status_shim.dll")
            if shim_dll is None:
                print("build_fmus: no mingw-w64 (x86_64-w64-mingw32-gcc): binaries/win64 keeps "
                      "pythonfmu's own DLL, without the shim")
        failed = False
        for spec in selected:
            fmu = build_one(spec, args.out, shim, shim_dll)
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
